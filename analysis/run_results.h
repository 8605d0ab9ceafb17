#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ems::analysis {

// One episode as the runner records it (results.json "episodes").
struct EpisodeRecord {
  std::string task;
  long long seed = 0;
  bool success = false;
  std::string reason;            // success, timeout, fault
  int steps = 0;                 // control ticks executed
  long long n_slow_actions = 0;  // executed actions per producing system
  long long n_fast_actions = 0;
  long long n_fused_actions = 0;
  long long slow_calls = 0;      // inferences per system
  long long fast_calls = 0;
  double inference_s_slow = 0;   // summed inference wall time per system
  double inference_s_fast = 0;
  double completion_s = 0;       // lockstep: sim seconds; realtime: wall seconds
  double wait_s = 0;             // time the arm had no action to execute
  long long idle_ticks = 0;      // ticks the arm held while a modelled inference was pending (SOURCE_WAIT)
};

struct RunSummary {
  double success_rate = 0;
  double rho_sw = 0;             // N_slow / N_fast over executed actions (fused excluded)
  double f_action_hz = 0;
  double mean_completion_s = 0;
};

// `clock` is "lockstep" or "realtime": f_action is executed actions / summed inference
// wall time in lockstep, executed actions / summed completion wall time in realtime.
// rho_sw is +inf (JSON null) when no fast action was executed.
RunSummary Summarize(const std::vector<EpisodeRecord>& episodes, const std::string& clock);

nlohmann::json ToJson(const EpisodeRecord& episode);
EpisodeRecord EpisodeFromJson(const nlohmann::json& json);
nlohmann::json ResultsJson(const std::string& experiment, const std::string& clock, const std::string& system,
                           const std::vector<EpisodeRecord>& episodes);

}  // namespace ems::analysis
