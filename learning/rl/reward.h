#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/rl/replay.h"

namespace ems::learning::rl {

// The switcher's reward (the source work's): the episode's outcome R = +r on success,
// -r on failure, spread evenly as r_t = R / T over its T executed ticks, minus a cost
// for every slow call. A decision at tick t_k holds until the next boundary t_{k+1},
// so its transition's reward is R (t_{k+1} - t_k) / T - cost [a_k = slow] and it
// bootstraps with gamma^(t_{k+1} - t_k) (intra-decision ticks are not discounted:
// with gamma = 1 the return from tick t is exactly R (T - t) / T).
// With modelled latency a slow call really costs the idle ticks it causes (the arm held
// while its chunk is pending): idle_tick_cost is charged per idle tick to the decision
// during which it falls (issue 13).
struct RewardConfig {
  double outcome_reward = 1.0;   // r: +r on success, -r on failure
  double slow_call_cost = 0.0;   // subtracted from every decision that calls the slow system
  double idle_tick_cost = 0.0;   // subtracted per idle (SOURCE_WAIT) tick within the decision
};
nlohmann::json ToJson(const RewardConfig& config);
RewardConfig RewardConfigFromJson(const nlohmann::json& j);

// One decision of an episode as the switcher made it.
struct DecisionRecord {
  Vector state;  // normalised s at the boundary
  int action = 0;
  int tick = 0;  // boundary tick
};

struct EpisodeOutcome {
  int steps = 0;             // T: ticks executed
  bool success = false;
  std::string reason;        // success, timeout, fault, ...
  Vector final_state;        // s after the last tick (next_state of the last decision)
  std::vector<int> idle_ticks;  // ticks the arm idled waiting for a modelled inference (any order)
};

// The episode's transitions in decision order; decisions at or after tick T (never
// executed) are dropped. Every episode end is terminal (done): the progress feature
// makes the step limit part of the state. Throws std::invalid_argument if the
// decisions' ticks are not increasing or T < 1.
std::vector<Transition> EpisodeTransitions(const std::vector<DecisionRecord>& decisions,
                                           const EpisodeOutcome& outcome, const RewardConfig& config);

}  // namespace ems::learning::rl
