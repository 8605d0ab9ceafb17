#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ems/robot_state_t.hpp"
#include "learning/rl/reward.h"
#include "learning/rl/switcher_state.h"
#include "robot/state_estimator.h"

namespace ems::learning::rl {

// Switcher transitions recovered from a run's log: one per executed decision
// boundary, s_t from ROBOT_STATE at the boundary's tick, a_t from SWITCH_DECISION,
// rewards from EPISODE END (reward.h), s_{t+1} at the next boundary. Logs of any
// switcher (S1 only, S2 only, fixed schedules, learned) give the same layout.
struct TransitionEpisode {
  std::string run;  // source label (the run folder)
  int64_t episode_id = 0;
  std::string task;
  int64_t seed = 0;
  bool success = false;
  std::string reason;      // success, timeout, ...
  int steps = 0;           // T
  std::vector<int> ticks;  // boundary tick per transition
  std::vector<Transition> transitions;
};

struct LogTransitions {
  std::vector<TransitionEpisode> episodes;  // ended, non-fault episodes with every boundary state
  std::vector<std::string> skipped;         // "episode 3: reason" for episodes left out
};

// Throws std::runtime_error naming the file if the log cannot be read. The states are
// the logged ROBOT_STATEs (lcmtypes/convert.h) in `layout` (the slow calls so far from
// the episode's logged decisions).
LogTransitions ReadLogTransitions(const std::string& log_path, const std::string& run_label, const RewardConfig& reward,
                                  const SwitcherStateLayout& layout = SwitcherStateLayout());

// D4RL-style offline-RL file, one row per transition, in episode order:
//   observations (N, D) float32       normalised s_t (switcher_state.h; D = 28 and the
//                                     layout's extra features)
//   actions (N,) int32                0 fast, 1 slow
//   rewards (N,) float32              R (ticks covered) / T - cost [slow]
//   next_observations (N, D) float32
//   terminals (N,) uint8              1 at the last decision of an episode that ended
//                                     in success or failure other than the step limit
//   timeouts (N,) uint8               1 at the last decision of an episode that hit
//                                     max_steps (also not bootstrapped by the learners:
//                                     the progress feature makes the limit part of s)
//   infos/steps (N,) int32            ticks the decision covered (bootstrap gamma^steps)
//   infos/ticks (N,) int32            boundary tick
//   infos/episode (N,) int32          index into the episode attributes below
// Root attributes: format "ems-switcher-transitions-1", feature_names, state_offset,
// state_scale, reward (JSON), episodes (JSON: run, episode_id, task, seed, success,
// reason, steps). Throws std::runtime_error naming the file on I/O errors.
void WriteD4rlHdf5(const std::string& path, const std::vector<TransitionEpisode>& episodes, const RewardConfig& reward,
                   const SwitcherStateLayout& layout = SwitcherStateLayout());

struct D4rlData {
  SwitcherStateLayout layout;        // from feature_names
  StateNormalization normalization;  // the state_normalization the observations were made with
  std::vector<Transition> transitions;
  nlohmann::json episodes;  // the episodes attribute
  nlohmann::json reward;    // the reward attribute
};
// Reads a file written by WriteD4rlHdf5; a missing dataset, a wrong shape or a feature
// list that is no layout of this build is a std::runtime_error naming the file and dataset.
D4rlData ReadD4rlHdf5(const std::string& path);

}  // namespace ems::learning::rl
