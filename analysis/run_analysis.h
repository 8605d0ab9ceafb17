#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/log_metrics.h"
#include "analysis/run_log.h"

namespace ems::analysis {

// A run folder (ems launch: log.lcm, results.json, config.yaml) analysed from its log.
struct RunAnalysis {
  std::string dir;
  std::string label;  // results.json "system", else config.yaml "system", else the folder name
  std::string experiment;
  std::string clock;     // lockstep / realtime
  std::string switcher;  // config.yaml switcher.kind ("" when unknown)
  // What makes two runs the same system (CombineByLabel): config.yaml's experiment,
  // policies (kind, model, executable, latency), switcher, fusion and waiting settings;
  // not trials, seeds or ports.
  std::string identity;
  double switcher_parameter = 0;  // every-k: k; random: slow_probability
  bool has_results = false;       // results.json was found and read
  RunLog log;
  std::vector<EpisodeMetrics> episodes;  // complete episodes, in id order
  std::vector<int64_t> lost_episodes;    // in the log but cut off before their end
  size_t missing_from_log = 0;           // results.json episodes the readable log does not hold
  std::vector<Mismatch> mismatches;      // log vs results.json
  GroupMetrics overall;
  std::map<std::string, GroupMetrics> by_task, by_suite;
  std::map<std::string, std::string> suite_of_task;
  SlowCallTiming slow_timing;
  std::vector<std::string> notes;  // what the reader should know (truncation, skipped events)
  size_t combined_from = 0;        // > 0: the episodes of this many runs (no log of its own)
  size_t sweep_problems = 0;       // a sweep setting's missing shards and repeated (task, seed) pairs
};

// Reads run_dir/log.lcm (and results.json, config.yaml when present). Throws
// std::runtime_error naming the file when there is no readable log.
RunAnalysis AnalyzeRun(const std::string& run_dir, const logger::LogDispatcher::Progress& progress = {});

// The runs of one system (one label, clock and identity, e.g. the process sets of one evaluation)
// as one: their episodes together and every group aggregated again, in order of first
// appearance; `dir` joins their folders; no log (no traces, timing or notes).
std::vector<RunAnalysis> CombineByLabel(const std::vector<RunAnalysis>& runs);
// The same for any grouping: runs with equal keys[i] become one (labelled as the first),
// in order of first appearance. Each combined run notes a (task, seed) pair that occurs
// more than once (counted in sweep_problems).
std::vector<RunAnalysis> CombineRuns(const std::vector<RunAnalysis>& runs, const std::vector<std::string>& keys);

// A sweep folder (ems sweep: DIR/sweep.json) analysed as one run per setting: every
// shard's run folder read and checked as AnalyzeRun does, the shards of a setting
// combined (labelled with the setting), and a setting whose shards are not all there
// noted and counted in sweep_problems. `shards` gets the shard runs themselves.
bool IsSweepDir(const std::string& dir);
std::vector<RunAnalysis> AnalyzeSweep(const std::string& dir, std::vector<RunAnalysis>* shards,
                                      const std::function<void(const std::string&)>& on_shard = {});
// run.overall, by_task, by_suite and suite_of_task from run.episodes.
void AggregateGroups(RunAnalysis& run);

// Runs of one system share a label (its name): those get their folder's name appended,
// "S2 (hold)", so the report's tables and episodes.csv tell them apart. `dirs[i]` is
// the folder of runs[i].
void DisambiguateLabels(std::vector<RunAnalysis>& runs, const std::vector<std::string>& dirs);

// The machine-readable summary of several runs (summary.json).
nlohmann::json SummaryJson(const std::vector<RunAnalysis>& runs);

// Suites in the published table's order (object, spatial, goal, long), then the others
// in name order.
std::vector<std::string> SuiteColumns(const std::vector<RunAnalysis>& runs);

}  // namespace ems::analysis
