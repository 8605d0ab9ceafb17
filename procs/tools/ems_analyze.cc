// ems analyze: recomputes a run's metrics from its log, checks them against
// results.json and writes report.html, summary.json and episodes.csv.
#include <cstdio>
#include <filesystem>

#include "analysis/progress_bar.h"
#include "analysis/report.h"
#include "analysis/run_analysis.h"
#include "procs/runtime/flags.h"

namespace {

constexpr const char* kUsage = R"(usage: ems analyze RUN_DIR... [--out DIR] [--strict]

Reads each run folder's log.lcm (and results.json, config.yaml), recomputes every
metric from the log and checks it against results.json: per task and suite S.R. with a
95 % Wilson interval, rho_sw, f_action (measured, and N_chunk x f_infer), completion
time, inference latency p50/p90/p99 per system, empty-queue wait, slow calls per
episode; switching timelines and when the slow system is called.
  --out DIR   output folder (default: RUN_DIR/analysis for one run, analysis/ for several)
  --strict    exit 1 when a recomputed count, outcome or sim-time metric does not match
              results.json, or episodes of results.json are not in the log (wall-clock
              differences between the logger's and the runner's receive times are
              reported but do not fail)
Writes DIR/report.html (self-contained), DIR/summary.json, DIR/episodes.csv. A
truncated log is analysed as far as it is complete (the report says where it stopped).
With two or more systems (runs with the same system name and clock, e.g. the process
sets of one evaluation, count as one) it also plots success against the slow share of
executed actions: DIR/frontier.png, beside the fixed schedules' line.
A sweep folder (ems sweep: RUN_DIR/sweep.json) counts as one run per setting: its shards
are read one by one and their episodes put together (Wilson intervals over the whole);
a setting with a shard missing or a task and seed twice is noted, and fails --strict.
)";

// Prints one run's (or sweep setting's) metrics and checks; returns the count of
// problems --strict fails on.
size_t PrintRun(const ems::analysis::RunAnalysis& run, const std::string& dir) {
  using namespace ems;
  size_t mismatches = run.sweep_problems;
  const analysis::GroupMetrics& g = run.overall;
  std::printf(
      "%s (%s, %s): %d episodes, S.R. %.1f %% [%.1f, %.1f], rho_sw %s, f_action %.1f Hz measured / %.1f Hz "
      "N_chunk x f_infer, completion %.2f s (successes %.2f s), slow calls/episode %.2f\n",
      run.label.c_str(), dir.c_str(), run.clock.c_str(), g.trials, 100 * g.success_rate, 100 * g.wilson95.low,
      100 * g.wilson95.high, g.rho_sw ? std::to_string(*g.rho_sw).substr(0, 5).c_str() : "none", g.f_action_measured_hz,
      g.f_action_chunk_hz, g.mean_completion_s, g.mean_success_completion_s, g.slow_calls_per_episode);
  std::string phases;
  for (const std::string& phase : analysis::TaskPhases()) {
    const auto found = run.slow_timing.ticks_by_phase.find(phase);  // none for a sweep setting (no log)
    if (found == run.slow_timing.ticks_by_phase.end() || found->second == 0) continue;
    const long long ticks = found->second;
    char item[96];
    std::snprintf(item, sizeof(item), "%s%s %lld (%.1f per 100 ticks)", phases.empty() ? "" : ", ", phase.c_str(),
                  run.slow_timing.calls_by_phase.at(phase), 100.0 * run.slow_timing.calls_by_phase.at(phase) / ticks);
    phases += item;
  }
  if (!phases.empty()) std::printf("  slow calls by phase: %s\n", phases.c_str());
  for (const std::string& note : run.notes) std::printf("  note: %s\n", note.c_str());
  if (run.missing_from_log > 0) {
    std::printf("  check: %zu episode(s) of results.json are not in the readable log\n", run.missing_from_log);
    mismatches += run.missing_from_log;
  }
  if (run.has_results) {
    if (run.mismatches.empty()) {
      std::printf("  check: every recomputed field matches results.json\n");
    } else {
      std::printf("  check: %zu mismatch(es) with results.json\n", run.mismatches.size());
      for (const analysis::Mismatch& m : run.mismatches) {
        std::printf("    episode %lld %s: log %s, results.json %s%s\n", static_cast<long long>(m.episode_id),
                    m.field.c_str(), m.logged.c_str(), m.recorded.c_str(),
                    m.timing ? " (wall-clock: logger vs runner receive times)" : "");
        mismatches += !m.timing;
      }
    }
  }
  return mismatches;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  return ems::procs::RunMain("ems analyze", [&] {
    procs::Flags flags(argc, argv, kUsage, {"out"}, {"strict"});
    const std::vector<std::string>& dirs = flags.positional();
    if (dirs.empty()) {
      std::fputs(kUsage, stderr);
      return 2;
    }
    const std::string out = flags.Get(
        "out", dirs.size() == 1 ? (std::filesystem::path(dirs[0]) / "analysis").string() : std::string("analysis"));
    std::vector<analysis::RunAnalysis> runs;
    size_t mismatches = 0;
    std::vector<std::string> run_dirs;  // one per entry of runs
    for (const std::string& dir : dirs) {
      if (analysis::IsSweepDir(dir)) {
        // A sweep: one row per setting, its shards' episodes together.
        for (analysis::RunAnalysis& setting : analysis::AnalyzeSweep(
                 dir, nullptr, [](const std::string& shard) { std::fprintf(stderr, "reading %s\n", shard.c_str()); })) {
          mismatches += PrintRun(setting, dir);
          run_dirs.push_back(dir + "#" + setting.label);
          runs.push_back(std::move(setting));
        }
        continue;
      }
      analysis::ProgressBar bar("reading " + dir);
      runs.push_back(analysis::AnalyzeRun(dir, [&](int64_t done, int64_t total) { bar.Update(done, total); }));
      bar.Finish();
      mismatches += PrintRun(runs.back(), dir);
      run_dirs.push_back(dir);
    }
    // The process sets of one evaluation are one system on the frontier.
    const std::vector<analysis::RunAnalysis> systems = analysis::CombineByLabel(runs);
    analysis::DisambiguateLabels(runs, run_dirs);
    analysis::WriteReport(runs, out, &systems);
    std::printf("wrote %s/report.html, summary.json, episodes.csv\n", out.c_str());
    return flags.Has("strict") && mismatches > 0 ? 1 : 0;
  });
}
