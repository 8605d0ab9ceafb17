#pragma once

#include <memory>
#include <string>

#include "learning/rl/nn.h"
#include "learning/rl/replay.h"

namespace ems::learning::rl {

// The enhanced DQN of the source work (Rainbow's parts without distributional; n-step
// returns optional, n_step):
// dueling head, NoisyNet exploration, double-Q targets, proportional prioritized replay,
// periodic hard target sync. Every part can be switched off for ablations; with
// noisy off, exploration is epsilon-greedy. Defaults as the small-scale DQN/PER/NoisyNet
// references use (lr 2.5e-4, gamma 0.99, batch 128, sync every 500, alpha 0.6,
// beta 0.4 -> 1, sigma0 0.5).
struct DqnConfig {
  std::vector<int> hidden = {64, 64};  // MLP widths
  bool dueling = true;
  bool noisy = true;
  double noisy_sigma0 = 0.5;
  bool double_q = true;  // online net picks argmax, target net evaluates it
  double gamma = 0.99;   // per tick; a decision covering k ticks bootstraps with gamma^k
  int n_step = 1;        // online: decisions per return (NStepTransitions); 0: Monte-Carlo
  double learning_rate = 2.5e-4;
  double max_grad_norm = 10.0;
  int batch_size = 128;
  int target_sync_every = 500;          // updates between hard target syncs; <= 0: never sync (target = online)
  double huber_delta = 1.0;             // Huber loss threshold; <= 0: squared error
  int learning_starts = 256;            // transitions in replay before updates start
  double updates_per_transition = 1.0;  // online: updates run after each episode per new transition
  double epsilon_start = 1.0;           // epsilon-greedy (noisy off only), linear decay ...
  double epsilon_end = 0.05;
  long long epsilon_decay_decisions = 5000;  // ... over this many exploring decisions
  ReplayConfig replay;
  unsigned long long seed = 1;

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("hidden", &hidden);
    archive->Visit("dueling", &dueling);
    archive->Visit("noisy", &noisy);
    archive->Visit("noisy_sigma0", &noisy_sigma0);
    archive->Visit("double_q", &double_q);
    archive->Visit("gamma", &gamma);
    archive->Visit("n_step", &n_step);
    archive->Visit("learning_rate", &learning_rate);
    archive->Visit("max_grad_norm", &max_grad_norm);
    archive->Visit("batch_size", &batch_size);
    archive->Visit("target_sync_every", &target_sync_every);
    archive->Visit("huber_delta", &huber_delta);
    archive->Visit("learning_starts", &learning_starts);
    archive->Visit("updates_per_transition", &updates_per_transition);
    archive->Visit("epsilon_start", &epsilon_start);
    archive->Visit("epsilon_end", &epsilon_end);
    archive->Visit("epsilon_decay_decisions", &epsilon_decay_decisions);
    archive->Visit("replay", &replay);
    archive->Visit("seed", &seed);
  }
};
nlohmann::json ToJson(const DqnConfig& config);
// Unknown keys are errors naming them (a typo must not silently train the default).
DqnConfig DqnConfigFromJson(const nlohmann::json& j);

struct DoubleQTargets {
  Vector targets;                 // r + discount * Q_target(s', a*)
  std::vector<int> next_actions;  // a* per sample
};
// Bootstrapped targets for a batch. next_q_online, next_q_target: actions x B (Q of s');
// discounts: gamma^steps (1 - done) per sample. double_q: a* = argmax of the online
// net's Q(s'); otherwise a* = argmax of the target net's (plain max).
DoubleQTargets ComputeTargets(const Matrix& next_q_online, const Matrix& next_q_target, const Vector& rewards,
                              const Vector& discounts, bool double_q);

struct UpdateStats {
  double loss = 0;  // importance-weighted mean Huber loss
  double mean_abs_td = 0;
  double mean_q = 0;
};

class DqnLearner {
 public:
  DqnLearner(int state_dim, DqnConfig config);

  // Greedy action and Q-values; explore: NoisyNet noise resampled per decision (or
  // epsilon-greedy when noisy is off). Without explore the noise is off: deterministic.
  int Act(const Vector& state, bool explore, Vector* q_values = nullptr);
  Vector QValues(const Vector& state);  // evaluation Q (noise off)

  void AddTransition(Transition transition) { replay_.Add(std::move(transition)); }
  bool ReadyToUpdate() const { return replay_.size() >= std::max(1, config_.learning_starts); }
  UpdateStats Update();  // one gradient step on a sampled batch

  // The price of a slow call, subtracted from a slow transition's reward when it is
  // sampled: the replay holds rewards without it, so a new price re-prices all of it.
  void SetSlowCallCost(double cost) { slow_call_cost_ = cost; }
  double slow_call_cost() const { return slow_call_cost_; }

  const DqnConfig& config() const { return config_; }
  const ReplayBuffer& replay() const { return replay_; }
  long long updates() const { return updates_; }
  long long decisions() const { return decisions_; }
  Network& online() { return *online_; }
  Network& target() { return *target_; }
  double epsilon() const;

  // Weights only (for a model folder): {"q": network}.
  nlohmann::json WeightsJson() const;
  void LoadWeightsJson(const nlohmann::json& j);  // throws std::invalid_argument on a mismatch
  // Everything to resume: config, both networks, optimiser, counters, generator; replay
  // in a binary file beside it.
  void SaveCheckpoint(const std::string& json_path, const std::string& replay_path) const;
  void LoadCheckpoint(const std::string& json_path, const std::string& replay_path);

 private:
  int state_dim_;
  DqnConfig config_;
  Rng rng_;
  std::unique_ptr<Network> online_, target_;
  std::unique_ptr<Adam> optimizer_;
  ReplayBuffer replay_;
  long long updates_ = 0;
  long long decisions_ = 0;
  double slow_call_cost_ = 0;
};

}  // namespace ems::learning::rl
