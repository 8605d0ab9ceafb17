#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/run_log.h"
#include "analysis/run_results.h"
#include "analysis/success_rate.h"
#include "robot/control_tick.h"

namespace ems::analysis {

using robot::kControlPeriodS;  // one control tick (robot/control_tick.h)

// One episode's metrics recomputed from its log trace.
struct EpisodeMetrics {
  int64_t episode_id = -1;
  std::string suite;
  EpisodeRecord record;                                // the runner's fields (results.json), recomputed
  bool complete = false;                               // ended in the log (END, or a stall the runner ended)
  double wall_s = 0;                                   // START -> END logger receive times, any clock (0 if unknown)
  int holds = 0;                                       // HOLD commands (no action to execute)
  int rerequests = 0;                                  // boundaries the fuser had to re-publish
  long long executable_slow = 0, executable_fast = 0;  // executable actions the calls predicted
  std::vector<double> latency_ms_slow, latency_ms_fast;
  std::string failure_class;  // analysis/failure_class.h ("success" for a success); set by AnalyzeRun
};

// `clock`: "lockstep" or "realtime" (as results.json). `stalled`: the runner moved on
// without an END (a later episode exists): ended as a fault at the last commanded tick.
EpisodeMetrics MeasureEpisode(const EpisodeTrace& trace, const std::string& clock, bool stalled);

// Percentile by linear interpolation between closest ranks (numpy's default); q in [0, 100].
// Throws std::invalid_argument on an empty set or q outside [0, 100].
double Percentile(std::vector<double> values, double q);

struct LatencyStats {
  long long calls = 0;
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, mean_ms = 0;
};
LatencyStats Latency(const std::vector<double>& latency_ms);

// Metrics of a group of episodes (a task, a suite, a run).
struct GroupMetrics {
  int trials = 0, successes = 0;
  double success_rate = 0;
  Interval wilson95;
  long long n_slow = 0, n_fast = 0, n_fused = 0, holds = 0;
  std::optional<double> rho_sw;     // N_slow / N_fast; none without fast actions
  double f_action_measured_hz = 0;  // lockstep: executed / inference s; realtime: executed / wall s
  double f_action_chunk_hz = 0;     // N_chunk x f_infer: executable actions predicted / inference s
  double f_action_chunk_slow_hz = 0, f_action_chunk_fast_hz = 0;  // the same per system
  double mean_steps = 0, mean_completion_s = 0, mean_wall_s = 0;
  double mean_success_completion_s = 0;  // completion over the successful episodes only
  double mean_wait_s = 0, total_wait_s = 0;
  long long idle_ticks = 0;  // ticks held for a pending modelled inference (SOURCE_WAIT)
  double mean_idle_ticks = 0;
  long long dropped_actions = 0;  // chunk actions dropped stale, superseded or blended away (DroppedActionTally)
  double mean_dropped_actions = 0;
  double slow_calls_per_episode = 0, fast_calls_per_episode = 0;
  LatencyStats latency_slow, latency_fast;
  std::map<std::string, int> failure_classes;  // episodes per failure class (every class, 0 if none)
};
GroupMetrics Aggregate(const std::vector<const EpisodeMetrics*>& episodes, const std::string& clock);
nlohmann::json ToJson(const GroupMetrics& metrics);

// A recomputed value that does not match results.json.
struct Mismatch {
  int64_t episode_id = -1;
  std::string field;
  std::string logged, recorded;  // from the log / from results.json
  // A wall-clock field (lockstep wait_s, realtime completion_s) outside its tolerance:
  // the log has the logger's receive times, results.json the runner's, and a logger
  // scheduled late under load shifts them. Reported, but not a wrong count.
  bool timing = false;
};
// Compares field by field: counts, success, reason and steps exactly; inference sums to
// 1 us; completion exactly in lockstep and to 0.1 s in realtime; waiting time to 2 ms a
// boundary + 5 % (the logger and the runner receive the same datagrams at slightly
// different times). Episodes are matched in order (episode id k = k-th record).
std::vector<Mismatch> CompareWithResults(const std::vector<EpisodeMetrics>& measured,
                                         const std::vector<EpisodeRecord>& recorded, const std::string& clock);

// When the slow system is called: calls by normalised episode time (observation tick /
// steps, `bins` equal bins) and by gripper state at the call, plus the slow share of the
// executed actions per time bin.
//
// And by task phase, from the gripper state of each tick (ROBOT_STATE gripper_closed,
// the last commanded state):
//   start      the first 10 ticks;
//   grasp      within 5 ticks of the gripper closing, release within 5 of it opening;
//   approach   open before the first grasp; transport: closed;
//   regrasp    open after a release when another grasp follows (recovery from a miss);
//   retreat    open after the last release.
// Earlier entries win where windows overlap (start over grasp over release).
struct SlowCallTiming {
  std::vector<long long> calls_by_time;
  std::vector<long long> executed_by_time, slow_executed_by_time;
  long long calls_gripper_open = 0, calls_gripper_closed = 0;
  long long ticks_gripper_open = 0, ticks_gripper_closed = 0;
  std::map<std::string, long long> calls_by_phase, ticks_by_phase;  // every phase present, 0 if none
};
// The phase names above, in task order.
const std::vector<std::string>& TaskPhases();
// The phase of each tick 0 .. steps-1 of an episode (see SlowCallTiming).
std::vector<std::string> PhaseOfTicks(const EpisodeTrace& trace, int steps);
SlowCallTiming TimeSlowCalls(const std::vector<const EpisodeTrace*>& traces, int bins = 10);
nlohmann::json ToJson(const SlowCallTiming& timing);

}  // namespace ems::analysis
