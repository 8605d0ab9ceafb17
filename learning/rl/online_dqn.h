#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "learning/rl/dqn.h"
#include "learning/rl/reward.h"
#include "learning/rl/switcher_model.h"

namespace ems::learning::rl {

// What `ems train switcher --algo dqn` writes to DIR/train_config.json for the switcher
// process that learns as it acts.
struct OnlineDqnSettings {
  DqnConfig dqn;
  RewardConfig reward;
  int checkpoint_every = 10;                // episodes between checkpoints (and model exports)
  int snapshot_every = 0;                   // > 0: also keep the model every this many episodes in
                                            // DIR/snapshots/episode_NNNNN (for choosing one on validation seeds)
  std::vector<std::string> state_features;  // extra groups of the switcher state (SwitcherStateLayout)
  std::string robot = "panda";              // whose joint ranges normalise the state (robot/arm_model.h)

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("dqn", &dqn);
    archive->Visit("reward", &reward);
    archive->Visit("checkpoint_every", &checkpoint_every);
    archive->Visit("snapshot_every", &snapshot_every);
    archive->Visit("state_features", &state_features);
    archive->Visit("robot", &robot);
  }
};
nlohmann::json ToJson(const OnlineDqnSettings& settings);
OnlineDqnSettings OnlineDqnSettingsFromJson(const nlohmann::json& j);  // unknown keys are errors

// Online enhanced-DQN training inside the switcher process. The training folder DIR:
//   train_config.json          settings (written by the trainer tool)
//   manifest.json, weights.json the latest exported model (a `dqn` model folder)
//   checkpoint/learner.json, checkpoint/replay.bin, checkpoint/trainer.json   resume state
//   learning_curve.csv         one row per finished episode (with the slow share and the
//                              slow call's price after it)
//   snapshots/episode_NNNNN/   the model after episode N (snapshot_every > 0), each a
//                              `dqn` model folder
// The replay holds the episode's n-step transitions (dqn.n_step; 1: one per decision,
// 0: Monte-Carlo returns to the episode's end), their rewards without the slow call's
// cost; the learner subtracts the current price when it samples them (a fixed cost, or a price that dual ascent moves
// towards reward.target_slow_share, SlowCallPrice).
// A new trainer resumes from DIR/checkpoint when it exists (a respawned switcher
// process or `--resume`) and drops curve rows past the checkpoint.
class OnlineDqnTrainer {
 public:
  explicit OnlineDqnTrainer(const std::string& dir);  // throws std::invalid_argument naming the file

  void StartEpisode();
  // Exploring decision on a normalised state; recorded for the episode's transitions.
  int Decide(const Vector& state, int tick, Vector* q_values);
  // Turns the episode into transitions, trains, appends to the curve, checkpoints.
  void EndEpisode(const EpisodeOutcome& outcome, const std::string& task);

  int episodes() const { return episodes_; }
  const SwitcherStateLayout& layout() const { return layout_; }
  const OnlineDqnSettings& settings() const { return settings_; }
  DqnLearner& learner() { return learner_; }
  const SlowCallPrice& price() const { return price_; }
  void Checkpoint();  // learner + replay + counters, then the model export

 private:
  SwitcherManifest Manifest() const;  // of the model as it is now
  std::string dir_;
  OnlineDqnSettings settings_;
  SwitcherStateLayout layout_;
  DqnLearner learner_;
  SlowCallPrice price_;  // the slow call's cost: fixed, or tracking reward.target_slow_share
  std::vector<DecisionRecord> decisions_;
  int episodes_ = 0;
  double wall_s_ = 0;  // training wall time before this process
  std::chrono::steady_clock::time_point started_;
};

}  // namespace ems::learning::rl
