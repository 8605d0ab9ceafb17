#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/run_log.h"
#include "learning/switcher.h"
#include "robot/state_estimator.h"

namespace ems::analysis {

// The switcher to evaluate counterfactually: a trained model folder (manifest.json:
// its "algorithm" or "kind" names the registered switcher kind, the folder is passed
// as SwitcherConfig::model_dir) or a registered kind name with `base`'s parameters
// (every-k, slow chunk length). Throws std::invalid_argument naming what is wrong.
learning::SwitcherConfig ResolveSwitcherSpec(const std::string& model_dir_or_kind,
                                             const learning::SwitcherConfig& base);

struct CounterfactualDecision {
  int64_t episode_id = 0;
  int64_t decision_id = 0;
  int tick = 0;
  int8_t logged_system = -1;  // -1: the log has no decision for this boundary
  int8_t replayed_system = 0;
  std::vector<float> q_values;  // the replayed switcher's predicted values (empty for schedules)
  std::vector<float> logged_q_values;
  bool state_at_tick = true;  // false: decided on the newest earlier state, as the switcher process does
};

struct CounterfactualReport {
  std::string algorithm;
  long long boundaries = 0;  // decisions replayed
  long long compared = 0;    // of which the log has the logged decision
  long long differ = 0;
  long long skipped_no_state = 0;  // boundaries before any state of their episode
  long long logged_slow = 0, replayed_slow = 0;
  std::vector<CounterfactualDecision> decisions;  // every replayed decision, in log order
};

// Feeds each episode's logged boundaries, with the logged robot state of the boundary's
// tick (lcmtypes/convert.h), to `switcher` (StartEpisode per episode, as the switcher process), and compares
// with the logged decisions. Open loop: the states are the ones the logged decisions
// produced, so decisions after the first difference are on states the replayed
// switcher would not have reached.
CounterfactualReport ReplaySwitcher(const RunLog& log, learning::Switcher& switcher);

nlohmann::json ToJson(const CounterfactualReport& report);

}  // namespace ems::analysis
