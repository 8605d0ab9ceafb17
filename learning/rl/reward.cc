#include "learning/rl/reward.h"

#include <algorithm>
#include <stdexcept>

#include "learning/config_archive.h"

namespace ems::learning::rl {

nlohmann::json ToJson(const RewardConfig& c) { return ConfigToJson(c); }

RewardConfig RewardConfigFromJson(const nlohmann::json& j) {
  const RewardConfig c = ConfigFromJson<RewardConfig>(j, "reward config");
  SlowCallPrice{c};  // checks the price's settings
  return c;
}

SlowCallPrice::SlowCallPrice(const RewardConfig& config) : config_(config), cost_(config.slow_call_cost) {
  if (!active()) return;
  if (config.target_slow_share > 1) throw std::invalid_argument("reward config: target_slow_share must be <= 1");
  if (!(config.cost_step > 0)) throw std::invalid_argument("reward config: cost_step must be > 0");
  if (!(config.share_smoothing > 0 && config.share_smoothing <= 1)) {
    throw std::invalid_argument("reward config: share_smoothing must be in (0, 1]");
  }
  if (!(config.max_cost >= config.slow_call_cost && config.slow_call_cost >= 0)) {
    throw std::invalid_argument("reward config: need 0 <= slow_call_cost <= max_cost");
  }
}

void SlowCallPrice::Observe(double episode_slow_share) {
  if (!active()) return;
  share_ = share_ < 0 ? episode_slow_share
                      : (1 - config_.share_smoothing) * share_ + config_.share_smoothing * episode_slow_share;
  cost_ =
      std::clamp(cost_ + config_.cost_step * (episode_slow_share - config_.target_slow_share), 0.0, config_.max_cost);
}

double SlowShare(const std::vector<Transition>& transitions) {
  int slow = 0, all = 0;
  for (const Transition& t : transitions) {
    all += t.steps;
    if (t.action == 1) slow += t.steps;
  }
  return all > 0 ? static_cast<double>(slow) / all : 0.0;
}

std::vector<Transition> EpisodeTransitions(const std::vector<DecisionRecord>& decisions, const EpisodeOutcome& outcome,
                                           const RewardConfig& config) {
  if (outcome.steps < 1) throw std::invalid_argument("episode transitions: the episode has no executed ticks");
  std::vector<const DecisionRecord*> executed;
  for (const DecisionRecord& decision : decisions) {
    if (!executed.empty() && decision.tick <= executed.back()->tick) {
      throw std::invalid_argument("episode transitions: decision ticks must increase (tick " +
                                  std::to_string(decision.tick) + " after " + std::to_string(executed.back()->tick) +
                                  ")");
    }
    if (decision.tick >= 0 && decision.tick < outcome.steps) executed.push_back(&decision);
  }
  const double outcome_reward = outcome.success ? config.outcome_reward : -config.outcome_reward;
  const double per_tick = outcome_reward / outcome.steps;
  std::vector<Transition> transitions;
  for (size_t k = 0; k < executed.size(); ++k) {
    const bool last = k + 1 == executed.size();
    const int end_tick = last ? outcome.steps : executed[k + 1]->tick;
    Transition t;
    t.state = executed[k]->state;
    t.action = executed[k]->action;
    t.steps = end_tick - executed[k]->tick;
    const int first_tick = executed[k]->tick;
    const auto idle = std::count_if(outcome.idle_ticks.begin(), outcome.idle_ticks.end(),
                                    [&](int tick) { return tick >= first_tick && tick < end_tick; });
    t.reward = per_tick * t.steps - (t.action == 1 ? config.slow_call_cost : 0.0) -
               config.idle_tick_cost * static_cast<double>(idle) - config.tick_cost * t.steps;
    if (last) {
      t.next_state = outcome.final_state.size() == t.state.size() ? outcome.final_state : t.state;  // unused: done
    } else {
      t.next_state = executed[k + 1]->state;
    }
    t.done = last;
    transitions.push_back(std::move(t));
  }
  return transitions;
}

}  // namespace ems::learning::rl
