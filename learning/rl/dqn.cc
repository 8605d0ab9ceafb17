#include "learning/rl/dqn.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "learning/config_archive.h"

namespace ems::learning::rl {

namespace {

NetworkConfig QNetworkConfig(int state_dim, const DqnConfig& c) {
  NetworkConfig n;
  n.inputs = state_dim;
  n.hidden = c.hidden;
  n.outputs = 2;
  n.dueling = c.dueling;
  n.noisy = c.noisy;
  n.noisy_sigma0 = c.noisy_sigma0;
  return n;
}

}  // namespace

nlohmann::json ToJson(const DqnConfig& c) { return ConfigToJson(c); }

DqnConfig DqnConfigFromJson(const nlohmann::json& j) {
  const DqnConfig c = ConfigFromJson<DqnConfig>(j, "dqn config");
  if (c.batch_size < 1) throw std::invalid_argument("dqn config: batch_size must be >= 1");
  if (!(c.gamma >= 0 && c.gamma <= 1)) throw std::invalid_argument("dqn config: gamma must be in [0, 1]");
  if (c.n_step < 0) throw std::invalid_argument("dqn config: n_step must be >= 0 (0: Monte-Carlo returns)");
  return c;
}

DoubleQTargets ComputeTargets(const Matrix& next_q_online, const Matrix& next_q_target, const Vector& rewards,
                              const Vector& discounts, bool double_q) {
  const int batch = static_cast<int>(rewards.size());
  DoubleQTargets out;
  out.targets.resize(batch);
  out.next_actions.resize(batch);
  for (int i = 0; i < batch; ++i) {
    int best = 0;
    (double_q ? next_q_online : next_q_target).col(i).maxCoeff(&best);
    out.next_actions[i] = best;
    out.targets[i] = rewards[i] + discounts[i] * next_q_target(best, i);
  }
  return out;
}

DqnLearner::DqnLearner(int state_dim, DqnConfig config)
    : state_dim_(state_dim), config_(std::move(config)), rng_(config_.seed), replay_(config_.replay) {
  online_ = std::make_unique<Network>(QNetworkConfig(state_dim, config_), rng_);
  target_ = std::make_unique<Network>(QNetworkConfig(state_dim, config_), rng_);
  target_->CopyWeightsFrom(*online_);
  AdamConfig adam;
  adam.learning_rate = config_.learning_rate;
  adam.max_grad_norm = config_.max_grad_norm;
  optimizer_ = std::make_unique<Adam>(online_->Parameters(), adam);
}

double DqnLearner::epsilon() const {
  if (config_.noisy) return 0.0;
  if (config_.epsilon_decay_decisions <= 0) return config_.epsilon_end;
  const double fraction =
      std::min(1.0, static_cast<double>(decisions_) / static_cast<double>(config_.epsilon_decay_decisions));
  return config_.epsilon_start + fraction * (config_.epsilon_end - config_.epsilon_start);
}

Vector DqnLearner::QValues(const Vector& state) {
  online_->EnableNoise(false);
  return online_->Forward(state);
}

int DqnLearner::Act(const Vector& state, bool explore, Vector* q_values) {
  Vector q;
  int action = 0;
  if (explore && config_.noisy) {
    online_->EnableNoise(true);
    online_->ResampleNoise(rng_);
    q = online_->Forward(state);
  } else {
    q = QValues(state);
  }
  q.maxCoeff(&action);
  if (explore && !config_.noisy) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (unit(rng_) < epsilon()) action = unit(rng_) < 0.5 ? 0 : 1;
  }
  if (explore) ++decisions_;
  if (q_values) *q_values = q;
  return action;
}

UpdateStats DqnLearner::Update() {
  const int batch = config_.batch_size;
  const SampledBatch sample = replay_.Sample(batch, AnnealedBeta(config_.replay, updates_), rng_);
  Matrix states(state_dim_, batch), next_states(state_dim_, batch);
  Vector rewards(batch), discounts(batch);
  std::vector<int> actions(batch);
  for (int i = 0; i < batch; ++i) {
    const Transition& t = replay_.at(sample.indices[i]);
    states.col(i) = t.state;
    next_states.col(i) = t.next_state;
    rewards[i] = PricedReward(t, slow_call_cost_);
    discounts[i] = t.done ? 0.0 : std::pow(config_.gamma, t.steps);
    actions[i] = t.action;
  }
  // Fresh noise for the update (NoisyNet: independent noise for online and target nets).
  online_->EnableNoise(config_.noisy);
  target_->EnableNoise(config_.noisy);
  target_->ResampleNoise(rng_);
  const Matrix next_q_target = config_.target_sync_every > 0 ? target_->Forward(next_states) : Matrix();
  online_->ResampleNoise(rng_);
  const Matrix next_q_online = online_->Forward(next_states);
  const DoubleQTargets targets =
      ComputeTargets(next_q_online, config_.target_sync_every > 0 ? next_q_target : next_q_online, rewards, discounts,
                     config_.double_q);

  const Matrix q = online_->Forward(states);
  Matrix d_q = Matrix::Zero(q.rows(), q.cols());
  Vector abs_td(batch);
  UpdateStats stats;
  for (int i = 0; i < batch; ++i) {
    const double td = q(actions[i], i) - targets.targets[i];
    abs_td[i] = std::abs(td);
    const double w = sample.weights[i];
    double loss, grad;
    if (config_.huber_delta > 0 && abs_td[i] > config_.huber_delta) {
      loss = config_.huber_delta * (abs_td[i] - 0.5 * config_.huber_delta);
      grad = config_.huber_delta * (td > 0 ? 1.0 : -1.0);
    } else {
      loss = 0.5 * td * td;
      grad = td;
    }
    stats.loss += w * loss / batch;
    stats.mean_abs_td += abs_td[i] / batch;
    stats.mean_q += q(actions[i], i) / batch;
    d_q(actions[i], i) = w * grad / batch;
  }
  online_->ZeroGrad();
  online_->Backward(d_q);
  optimizer_->Step();
  if (config_.replay.prioritized) replay_.UpdatePriorities(sample.indices, abs_td);
  ++updates_;
  if (config_.target_sync_every > 0 && updates_ % config_.target_sync_every == 0) target_->CopyWeightsFrom(*online_);
  return stats;
}

nlohmann::json DqnLearner::WeightsJson() const { return {{"q", online_->ToJson()}}; }

void DqnLearner::LoadWeightsJson(const nlohmann::json& j) {
  if (!j.contains("q")) throw std::invalid_argument("dqn weights: no 'q' network");
  online_->LoadJson(j["q"]);
  target_->CopyWeightsFrom(*online_);
}

void DqnLearner::SaveCheckpoint(const std::string& json_path, const std::string& replay_path) const {
  std::ostringstream generator;
  generator << rng_;
  const nlohmann::json j = {{"config", ToJson(config_)},         {"state_dim", state_dim_},
                            {"online", online_->ToJson()},       {"target", target_->ToJson()},
                            {"optimizer", optimizer_->ToJson()}, {"updates", updates_},
                            {"decisions", decisions_},           {"rng", generator.str()},
                            {"slow_call_cost", slow_call_cost_}};
  const std::string temporary = json_path + ".tmp";
  {
    std::ofstream out(temporary);
    if (!out) throw std::runtime_error("cannot write " + temporary);
    out << j.dump();
  }
  replay_.Save(replay_path);
  if (std::rename(temporary.c_str(), json_path.c_str()) != 0) throw std::runtime_error("cannot write " + json_path);
}

void DqnLearner::LoadCheckpoint(const std::string& json_path, const std::string& replay_path) {
  std::ifstream in(json_path);
  if (!in) throw std::runtime_error("cannot read checkpoint " + json_path);
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& error) {
    throw std::runtime_error(json_path + ": " + error.what());
  }
  if (j["state_dim"].get<int>() != state_dim_ || j["config"] != ToJson(config_)) {
    throw std::runtime_error(json_path + ": checkpoint of another configuration (config " + j["config"].dump() + ")");
  }
  online_->LoadJson(j["online"]);
  target_->LoadJson(j["target"]);
  optimizer_->LoadJson(j["optimizer"]);
  updates_ = j["updates"];
  decisions_ = j["decisions"];
  slow_call_cost_ = j.value("slow_call_cost", 0.0);
  std::istringstream generator(j["rng"].get<std::string>());
  generator >> rng_;
  replay_.Load(replay_path);
}

}  // namespace ems::learning::rl
