#pragma once

#include <string>

namespace ems::analysis_test {

// Writes a small run folder (log.lcm, results.json, config.yaml) whose every metric is
// known by hand (the numbers are in analysis/run_analysis_test.cc). Deterministic: the
// same bytes every time. Three lockstep episodes:
//   1 spatial/red_cube_on_plate seed 100000, success, 14 ticks:
//     slow 5 | fused, fast, fast, fast | fused + slow 4 (fast->slow with the fast extra step)
//   2 spatial/bottle_in_basket seed 100001, timeout with one HOLD (the runner: fault), 6 ticks:
//     fast x4 | HOLD (boundary answered after 1 s) | fast
//   3 goal/put_bowl_on_plate seed 100000, success, 10 ticks: slow 5 | slow 5
// plus 3 events on an unknown channel, 2 ROBOT_STATE events of another message
// version (undecodable), one LCM_SELF_TEST event, 8x8 RGB views on CAMERAS.
void WriteSyntheticRun(const std::string& dir);

}  // namespace ems::analysis_test
