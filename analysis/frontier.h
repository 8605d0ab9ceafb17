#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/run_analysis.h"

namespace ems::analysis {

// One run as a point of the success / slow-call trade-off (issue 12's frontier).
struct FrontierPoint {
  std::string label;
  std::string family;    // S1 only, S2 only, fixed every-k, random, EMS-DQN, EMS-IQL, other
  double parameter = 0;  // every-k: k; random: p
  int trials = 0, successes = 0;
  double success_rate = 0;
  Interval wilson95;
  long long n_slow = 0, n_fast = 0;
  double slow_share = 0;         // N_slow / (N_slow + N_fast): finite for S2 only too
  std::optional<double> rho_sw;  // N_slow / N_fast
  // The fixed schedules' success at this point's slow share, linear between the two
  // fixed runs either side of it (every-k runs, and S1 only and S2 only as its ends;
  // none outside their range, and none for the fixed runs themselves); a learned
  // switcher is "above the fixed frontier" when its success exceeds it.
  std::optional<double> fixed_frontier_success;
};

// The runs' points, in the runs' order. A run's family comes from its config.yaml
// switcher kind (always-fast, always-slow, every-k, random, dqn, iql).
std::vector<FrontierPoint> Frontier(const std::vector<RunAnalysis>& runs);
nlohmann::json ToJson(const std::vector<FrontierPoint>& points);

// The figure: success rate (with Wilson 95 % bars) against the slow share of executed
// actions, each family in its own colour, the fixed schedules (S1 only, every-k, S2
// only) joined in order of their share; a point's label names it and its rho_sw. Throws std::runtime_error when the
// file cannot be written.
void WriteFrontierPng(const std::vector<FrontierPoint>& points, const std::string& path);

}  // namespace ems::analysis
