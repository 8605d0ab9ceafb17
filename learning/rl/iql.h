#pragma once

#include <memory>
#include <string>
#include <vector>

#include "learning/rl/nn.h"
#include "learning/rl/replay.h"

namespace ems::learning::rl {

// Implicit Q-learning (Kostrikov et al.) for the switcher's two discrete actions:
//   V(s)   <- expectile_tau of min(Q1', Q2')(s, a) over the data's actions,
//   Qi(s,a) <- r + gamma^steps (1 - done) V(s'),
//   pi     <- advantage-weighted behaviour cloning: maximise
//             min(exp(beta (Q'(s,a) - V(s))), clip) log pi(a | s) (categorical pi),
// with target critics Q1', Q2' tracking Q1, Q2 by Polyak averaging. Defaults as the
// IQL reference (tau 0.7, beta 3, clip 100, gamma 0.99, Polyak 0.005, lr 3e-4,
// batch 256), except 64 x 64 networks instead of 256 x 256: the switcher's state has
// 28 features and two actions, and a decision must take at most 50 us.
struct IqlConfig {
  std::vector<int> hidden = {64, 64};
  double expectile = 0.7;         // tau
  double beta = 3.0;              // inverse temperature of the advantage weights
  double advantage_clip = 100.0;  // exp(beta A) is clipped at this
  double gamma = 0.99;            // per tick
  double polyak = 0.005;          // target critic rate
  double learning_rate = 3e-4;
  int batch_size = 256;
  unsigned long long seed = 1;
  // The policy's weights use (A - mean) / std over the batch: with spread rewards the
  // advantages are ~1e-3, so exp(beta A) ~ 1 and AWR would only copy the behaviour.
  bool normalise_advantages = false;
  // How the switcher acts: "awr" (argmax of the extracted policy) or "greedy-q" (argmax
  // of min(Q1', Q2'), no policy extraction).
  std::string extraction = "awr";

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("hidden", &hidden);
    archive->Visit("expectile", &expectile);
    archive->Visit("beta", &beta);
    archive->Visit("advantage_clip", &advantage_clip);
    archive->Visit("gamma", &gamma);
    archive->Visit("polyak", &polyak);
    archive->Visit("learning_rate", &learning_rate);
    archive->Visit("batch_size", &batch_size);
    archive->Visit("seed", &seed);
    archive->Visit("normalise_advantages", &normalise_advantages);
    archive->Visit("extraction", &extraction);
  }
};
nlohmann::json ToJson(const IqlConfig& config);
IqlConfig IqlConfigFromJson(const nlohmann::json& j);  // unknown keys are errors

// |tau - 1(u < 0)| u^2: the expectile loss of residual u = target - prediction.
double ExpectileLoss(double residual, double tau);
// The tau-expectile of samples: the m minimising the mean expectile loss of x - m.
double SampleExpectile(const std::vector<double>& samples, double tau);
// Discrete AWR's closed-form policy: pi(a) ~ behaviour(a) min(exp(beta A(a)), clip).
Vector AwrPolicy(const Vector& behaviour, const Vector& advantages, double beta, double clip);

struct IqlStats {
  double value_loss = 0, q_loss = 0, policy_loss = 0, mean_advantage = 0;
};

class IqlLearner {
 public:
  IqlLearner(int state_dim, IqlConfig config);

  IqlStats Update(const std::vector<Transition>& data);  // one step on a uniform batch of `data`

  int Act(const Vector& state, Vector* q_values = nullptr);  // argmax pi; q_values: min target Q
  // What Act takes the argmax of (policy logits, or Q with greedy-q); q_values: min target Q.
  Vector ActionScores(const Vector& state, Vector* q_values = nullptr);
  Vector Policy(const Vector& state);   // pi(. | s)
  Vector QValues(const Vector& state);  // min(Q1', Q2')(s, .)
  double Value(const Vector& state);

  const IqlConfig& config() const { return config_; }
  long long steps() const { return steps_; }

  nlohmann::json WeightsJson() const;  // {q1, q2 (target critics), value, policy}
  void LoadWeightsJson(const nlohmann::json& j);
  void SaveCheckpoint(const std::string& path) const;
  void LoadCheckpoint(const std::string& path);  // throws std::runtime_error naming the file

 private:
  int state_dim_;
  IqlConfig config_;
  Rng rng_;
  std::unique_ptr<Network> q1_, q2_, q1_target_, q2_target_, value_, policy_;
  std::unique_ptr<Adam> q1_optimizer_, q2_optimizer_, value_optimizer_, policy_optimizer_;
  long long steps_ = 0;
};

}  // namespace ems::learning::rl
