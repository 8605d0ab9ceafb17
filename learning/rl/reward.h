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
// during which it falls (issue 13). tick_cost charges time itself: every executed tick
// of the decision (idle ones included), so the return prefers the shorter episode of
// two equal outcomes and the switcher learns completion time, not only success.
// With target_slow_share in [0, 1] the slow call's cost is not fixed but a price that
// online training sets (SlowCallPrice): slow_call_cost is then only its starting value.
struct RewardConfig {
  double outcome_reward = 1.0;    // r: +r on success, -r on failure
  double slow_call_cost = 0.0;    // subtracted from every decision that calls the slow system
  double idle_tick_cost = 0.0;    // subtracted per idle (SOURCE_WAIT) tick within the decision
  double tick_cost = 0.0;         // subtracted per tick of the decision, whatever ran it
  double target_slow_share = -1;  // < 0: fixed cost; else the share of executed ticks the slow system should run
  double cost_step = 0.5;         // dual-ascent step of the price per unit of share error, per episode
  double share_smoothing = 0.05;  // weight of each episode in the running slow share the price follows
  double max_cost = 10.0;         // the price stays in [0, max_cost]

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("outcome_reward", &outcome_reward);
    archive->Visit("slow_call_cost", &slow_call_cost);
    archive->Visit("idle_tick_cost", &idle_tick_cost);
    archive->Visit("tick_cost", &tick_cost);
    archive->Visit("target_slow_share", &target_slow_share);
    archive->Visit("cost_step", &cost_step);
    archive->Visit("share_smoothing", &share_smoothing);
    archive->Visit("max_cost", &max_cost);
  }
};
nlohmann::json ToJson(const RewardConfig& config);
RewardConfig RewardConfigFromJson(const nlohmann::json& j);

// The slow call's price as a Lagrange multiplier (dual ascent): after every episode
//   cost   <- clamp(cost + step (episode_share - target), 0, max_cost)
// so the cost rises while the switcher calls System 2 for more than the target share
// of the ticks and falls while it calls it less; at a fixed point the mean share is the
// target. The price follows each episode's share itself: a price that followed a
// smoothed share would lag it and swing around the target. For reporting, share() is
// the running mean (1 - w) share + w episode_share (w = share_smoothing; the first
// episode sets it outright).
class SlowCallPrice {
 public:
  explicit SlowCallPrice(const RewardConfig& config);  // throws std::invalid_argument on bad settings
  bool active() const { return config_.target_slow_share >= 0; }
  double cost() const { return cost_; }
  double share() const { return share_; }   // running slow share (< 0 before the first episode)
  void Observe(double episode_slow_share);  // a no-op when not active
  void Restore(double cost, double share) { cost_ = cost, share_ = share; }

 private:
  RewardConfig config_;
  double cost_ = 0;
  double share_ = -1;
};

// The share of an episode's executed ticks that slow decisions covered.
double SlowShare(const std::vector<Transition>& transitions);

// One decision of an episode as the switcher made it.
struct DecisionRecord {
  Vector state;  // normalised s at the boundary
  int action = 0;
  int tick = 0;  // boundary tick
};

struct EpisodeOutcome {
  int steps = 0;  // T: ticks executed
  bool success = false;
  std::string reason;           // success, timeout, fault, ...
  Vector final_state;           // s after the last tick (next_state of the last decision)
  std::vector<int> idle_ticks;  // ticks the arm idled waiting for a modelled inference (any order)
};

// The episode's transitions in decision order; decisions at or after tick T (never
// executed) are dropped. Every episode end is terminal (done): the progress feature
// makes the step limit part of the state. Throws std::invalid_argument if the
// decisions' ticks are not increasing or T < 1.
std::vector<Transition> EpisodeTransitions(const std::vector<DecisionRecord>& decisions, const EpisodeOutcome& outcome,
                                           const RewardConfig& config);

}  // namespace ems::learning::rl
