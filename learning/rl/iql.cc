#include "learning/rl/iql.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "learning/config_archive.h"

namespace ems::learning::rl {

namespace {

NetworkConfig Mlp(int inputs, const std::vector<int>& hidden, int outputs) {
  NetworkConfig n;
  n.inputs = inputs;
  n.hidden = hidden;
  n.outputs = outputs;
  return n;
}

std::unique_ptr<Adam> MakeAdam(Network& network, double learning_rate) {
  AdamConfig adam;
  adam.learning_rate = learning_rate;
  adam.max_grad_norm = 0;  // IQL's reference does not clip
  return std::make_unique<Adam>(network.Parameters(), adam);
}

}  // namespace

nlohmann::json ToJson(const IqlConfig& c) { return ConfigToJson(c); }

IqlConfig IqlConfigFromJson(const nlohmann::json& j) {
  const IqlConfig c = ConfigFromJson<IqlConfig>(j, "iql config");
  if (c.extraction != "awr" && c.extraction != "greedy-q") {
    throw std::invalid_argument("iql config: extraction must be awr or greedy-q, not '" + c.extraction + "'");
  }
  if (!(c.expectile > 0 && c.expectile < 1)) throw std::invalid_argument("iql config: expectile must be in (0, 1)");
  if (c.batch_size < 1) throw std::invalid_argument("iql config: batch_size must be >= 1");
  return c;
}

double ExpectileLoss(double residual, double tau) {
  return std::abs(tau - (residual < 0 ? 1.0 : 0.0)) * residual * residual;
}

double SampleExpectile(const std::vector<double>& samples, double tau) {
  if (samples.empty()) throw std::invalid_argument("SampleExpectile: no samples");
  // The minimiser is the fixed point m = sum w_i x_i / sum w_i, w_i = |tau - 1(x_i < m)|;
  // iterating it converges in finitely many steps (the weights change only when m
  // crosses a sample).
  double m = 0;
  for (double x : samples) m += x / samples.size();
  for (int iteration = 0; iteration < 1000; ++iteration) {
    double weighted = 0, total = 0;
    for (double x : samples) {
      const double w = x < m ? 1.0 - tau : tau;
      weighted += w * x;
      total += w;
    }
    const double next = weighted / total;
    if (next == m) break;
    m = next;
  }
  return m;
}

Vector AwrPolicy(const Vector& behaviour, const Vector& advantages, double beta, double clip) {
  Vector weights = (beta * advantages).array().exp().min(clip).matrix().cwiseProduct(behaviour);
  return weights / weights.sum();
}

IqlLearner::IqlLearner(int state_dim, IqlConfig config)
    : state_dim_(state_dim), config_(std::move(config)), rng_(config_.seed) {
  q1_ = std::make_unique<Network>(Mlp(state_dim, config_.hidden, 2), rng_);
  q2_ = std::make_unique<Network>(Mlp(state_dim, config_.hidden, 2), rng_);
  q1_target_ = std::make_unique<Network>(Mlp(state_dim, config_.hidden, 2), rng_);
  q2_target_ = std::make_unique<Network>(Mlp(state_dim, config_.hidden, 2), rng_);
  value_ = std::make_unique<Network>(Mlp(state_dim, config_.hidden, 1), rng_);
  policy_ = std::make_unique<Network>(Mlp(state_dim, config_.hidden, 2), rng_);
  q1_target_->CopyWeightsFrom(*q1_);
  q2_target_->CopyWeightsFrom(*q2_);
  q1_optimizer_ = MakeAdam(*q1_, config_.learning_rate);
  q2_optimizer_ = MakeAdam(*q2_, config_.learning_rate);
  value_optimizer_ = MakeAdam(*value_, config_.learning_rate);
  policy_optimizer_ = MakeAdam(*policy_, config_.learning_rate);
}

IqlStats IqlLearner::Update(const std::vector<Transition>& data) {
  if (data.empty()) throw std::invalid_argument("IQL update: empty dataset");
  const int batch = config_.batch_size;
  std::uniform_int_distribution<size_t> pick(0, data.size() - 1);
  Matrix states(state_dim_, batch), next_states(state_dim_, batch);
  Vector rewards(batch), discounts(batch);
  std::vector<int> actions(batch);
  for (int i = 0; i < batch; ++i) {
    const Transition& t = data[pick(rng_)];
    if (t.state.size() != state_dim_ || t.next_state.size() != state_dim_ || t.action < 0 || t.action > 1) {
      throw std::invalid_argument("IQL update: a transition of the wrong shape");
    }
    states.col(i) = t.state;
    next_states.col(i) = t.next_state;
    rewards[i] = t.reward;
    discounts[i] = t.done ? 0.0 : std::pow(config_.gamma, t.steps);
    actions[i] = t.action;
  }
  IqlStats stats;
  const Matrix target_q = q1_target_->Forward(states).cwiseMin(q2_target_->Forward(states));
  Vector q_taken(batch);
  for (int i = 0; i < batch; ++i) q_taken[i] = target_q(actions[i], i);

  // V: expectile regression toward the target critics' Q of the logged action.
  const Matrix v = value_->Forward(states);
  Matrix d_v(1, batch);
  Vector advantages(batch);
  for (int i = 0; i < batch; ++i) {
    const double u = q_taken[i] - v(0, i);
    advantages[i] = u;
    stats.value_loss += ExpectileLoss(u, config_.expectile) / batch;
    d_v(0, i) = -2.0 * std::abs(config_.expectile - (u < 0 ? 1.0 : 0.0)) * u / batch;
  }
  value_->ZeroGrad();
  value_->Backward(d_v);
  value_optimizer_->Step();

  // Q: regression to r + gamma^k V(s') with the updated V.
  const Matrix next_v = value_->Forward(next_states);
  for (auto [critic, optimizer] :
       {std::pair{q1_.get(), q1_optimizer_.get()}, std::pair{q2_.get(), q2_optimizer_.get()}}) {
    const Matrix q = critic->Forward(states);
    Matrix d_q = Matrix::Zero(2, batch);
    for (int i = 0; i < batch; ++i) {
      const double td = q(actions[i], i) - (rewards[i] + discounts[i] * next_v(0, i));
      stats.q_loss += 0.5 * td * td / batch;
      d_q(actions[i], i) = td / batch;
    }
    critic->ZeroGrad();
    critic->Backward(d_q);
    optimizer->Step();
  }

  // pi: advantage-weighted log-likelihood of the logged action.
  Vector weighting = advantages;
  if (config_.normalise_advantages && batch > 1) {
    const double mean = advantages.mean();
    const double std = std::sqrt((advantages.array() - mean).square().sum() / (batch - 1));
    weighting = (advantages.array() - mean) / std::max(std, 1e-8);
  }
  const Matrix logits = policy_->Forward(states);
  const Matrix probabilities = Softmax(logits);
  const Matrix log_probabilities = LogSoftmax(logits);
  Matrix d_logits = probabilities;
  for (int i = 0; i < batch; ++i) {
    const double weight = std::min(std::exp(config_.beta * weighting[i]), config_.advantage_clip);
    stats.policy_loss -= weight * log_probabilities(actions[i], i) / batch;
    stats.mean_advantage += advantages[i] / batch;
    d_logits.col(i) *= weight / batch;
    d_logits(actions[i], i) -= weight / batch;
  }
  policy_->ZeroGrad();
  policy_->Backward(d_logits);
  policy_optimizer_->Step();

  q1_target_->PolyakUpdateFrom(*q1_, config_.polyak);
  q2_target_->PolyakUpdateFrom(*q2_, config_.polyak);
  ++steps_;
  return stats;
}

Vector IqlLearner::Policy(const Vector& state) { return Softmax(policy_->Forward(state)); }

Vector IqlLearner::QValues(const Vector& state) {
  return q1_target_->Forward(state).cwiseMin(q2_target_->Forward(state));
}

double IqlLearner::Value(const Vector& state) { return value_->Forward(state)(0, 0); }

Vector IqlLearner::ActionScores(const Vector& state, Vector* q_values) {
  const bool greedy = config_.extraction == "greedy-q";
  Vector q;
  if (greedy || q_values) q = QValues(state);  // computed once, whichever needs it
  if (q_values) *q_values = q;
  return greedy ? q : Vector(policy_->Forward(state).col(0));
}

int IqlLearner::Act(const Vector& state, Vector* q_values) {
  int action = 0;
  ActionScores(state, q_values).maxCoeff(&action);
  return action;
}

nlohmann::json IqlLearner::WeightsJson() const {
  return {{"q1", q1_target_->ToJson()},
          {"q2", q2_target_->ToJson()},
          {"value", value_->ToJson()},
          {"policy", policy_->ToJson()}};
}

void IqlLearner::LoadWeightsJson(const nlohmann::json& j) {
  for (const char* key : {"q1", "q2", "value", "policy"}) {
    if (!j.contains(key)) throw std::invalid_argument(std::string("iql weights: no '") + key + "' network");
  }
  q1_target_->LoadJson(j["q1"]);
  q2_target_->LoadJson(j["q2"]);
  q1_->CopyWeightsFrom(*q1_target_);
  q2_->CopyWeightsFrom(*q2_target_);
  value_->LoadJson(j["value"]);
  policy_->LoadJson(j["policy"]);
}

void IqlLearner::SaveCheckpoint(const std::string& path) const {
  std::ostringstream generator;
  generator << rng_;
  const nlohmann::json j = {{"config", ToJson(config_)},
                            {"state_dim", state_dim_},
                            {"steps", steps_},
                            {"rng", generator.str()},
                            {"networks",
                             {{"q1", q1_->ToJson()},
                              {"q2", q2_->ToJson()},
                              {"q1_target", q1_target_->ToJson()},
                              {"q2_target", q2_target_->ToJson()},
                              {"value", value_->ToJson()},
                              {"policy", policy_->ToJson()}}},
                            {"optimizers",
                             {{"q1", q1_optimizer_->ToJson()},
                              {"q2", q2_optimizer_->ToJson()},
                              {"value", value_optimizer_->ToJson()},
                              {"policy", policy_optimizer_->ToJson()}}}};
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary);
    if (!out) throw std::runtime_error("cannot write " + temporary);
    out << j.dump();
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot write " + path);
}

void IqlLearner::LoadCheckpoint(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read checkpoint " + path);
  nlohmann::json j;
  try {
    in >> j;
    if (j.at("state_dim").get<int>() != state_dim_ || j.at("config") != ToJson(config_)) {
      throw std::runtime_error(path + ": checkpoint of another configuration (config " + j["config"].dump() + ")");
    }
    const auto& n = j.at("networks");
    q1_->LoadJson(n.at("q1"));
    q2_->LoadJson(n.at("q2"));
    q1_target_->LoadJson(n.at("q1_target"));
    q2_target_->LoadJson(n.at("q2_target"));
    value_->LoadJson(n.at("value"));
    policy_->LoadJson(n.at("policy"));
    const auto& o = j.at("optimizers");
    q1_optimizer_->LoadJson(o.at("q1"));
    q2_optimizer_->LoadJson(o.at("q2"));
    value_optimizer_->LoadJson(o.at("value"));
    policy_optimizer_->LoadJson(o.at("policy"));
    steps_ = j.at("steps");
    std::istringstream generator(j.at("rng").get<std::string>());
    generator >> rng_;
  } catch (const nlohmann::json::exception& error) {
    throw std::runtime_error(path + ": " + error.what());
  } catch (const std::invalid_argument& error) {
    throw std::runtime_error(path + ": " + error.what());
  }
}

}  // namespace ems::learning::rl
