// ems dataset build: LCM logs of runs -> a robomimic/LIBERO-layout HDF5 of demos.
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "logger/episode_log.h"
#include "logger/hdf5_dataset.h"
#include "procs/flags.h"

namespace {
constexpr const char* kUsage = R"(usage: ems dataset build RUN_DIR|LOG... --out FILE.h5 [--keep success|all]
                         [--match-counts REFERENCE.h5]

Reads each run's log.lcm (or a .lcm file given directly) with LCM's LogFile API and
writes every episode (--keep success: only successful ones, the default) as
data/demo_<i> in the robomimic / LIBERO layout: obs/agentview_rgb, obs/eye_in_hand_rgb,
obs/ee_pos, obs/ee_ori, obs/gripper_states, obs/joint_states, actions, rewards, dones,
with attributes task, instruction, seed, success, source_policy. A truncated log
converts what is complete; the report names the byte offset where reading stopped.

--match-counts gives the output REFERENCE.h5's demo count: each task keeps at most as
many episodes as REFERENCE.h5 has demos of that task (the first ones in input order);
a task that falls short is filled from the other tasks' remaining episodes, one per
task in turn, and the report lists each task's count against the reference. Stage II
gets the demo count of Stage I this way.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  try {
    procs::Flags flags(argc, argv, kUsage, {"out", "keep", "match-counts"}, {});
    std::vector<std::string> inputs = flags.positional();
    if (!inputs.empty() && inputs.front() == "build") inputs.erase(inputs.begin());
    if (inputs.empty() || !flags.Has("out")) throw std::invalid_argument("need RUN_DIR... and --out (see --help)");
    const std::string keep = flags.GetChoice("keep", "success", {"success", "all"});
    std::vector<logger::EpisodeLog> logs;
    std::vector<const logger::EpisodeRecordLog*> selected;
    std::vector<std::string> run_names;
    logs.reserve(inputs.size());
    for (const std::string& input : inputs) {
      const std::filesystem::path path =
          std::filesystem::is_directory(input) ? std::filesystem::path(input) / "log.lcm" : std::filesystem::path(input);
      logs.push_back(logger::ReadEpisodes(path.string()));
      const logger::EpisodeLog& log = logs.back();
      int kept = 0, incomplete = 0;
      for (const logger::EpisodeRecordLog& e : log.episodes) {
        if (!e.ended) {
          ++incomplete;
          std::printf("  %s: episode %lld (%s) has no END: %zu complete ticks not converted\n", path.c_str(),
                      static_cast<long long>(e.episode_id), e.task.c_str(), e.ticks.size());
          continue;
        }
        if (!e.incomplete_ticks.empty()) {
          std::printf("  %s: episode %lld misses parts of %zu ticks (first %d): skipped\n", path.c_str(),
                      static_cast<long long>(e.episode_id), e.incomplete_ticks.size(), e.incomplete_ticks.front());
          ++incomplete;
          continue;
        }
        if (keep == "success" && !e.success) continue;
        selected.push_back(&e);
        run_names.push_back(std::filesystem::path(input).filename().string());
        ++kept;
      }
      std::printf("%s: %zu episodes, %d kept, %d incomplete%s\n", path.c_str(), log.episodes.size(), kept, incomplete,
                  log.summary.complete ? ""
                                       : (", log truncated: read " + std::to_string(log.summary.bytes_read) + " of " +
                                          std::to_string(log.summary.file_bytes) + " bytes")
                                             .c_str());
    }
    if (flags.Has("match-counts")) {
      const std::string reference = flags.Get("match-counts", "");
      const std::map<std::string, int> caps = logger::DemoCountsPerTask(reference);
      std::vector<std::string> tasks;
      for (const logger::EpisodeRecordLog* e : selected) tasks.push_back(e->task);
      std::vector<const logger::EpisodeRecordLog*> capped;
      std::vector<std::string> capped_runs;
      std::map<std::string, int> kept;
      for (size_t i : logger::MatchCounts(tasks, caps)) {
        capped.push_back(selected[i]);
        capped_runs.push_back(run_names[i]);
        ++kept[tasks[i]];
      }
      int reference_total = 0;
      for (const auto& [task, want] : caps) {
        reference_total += want;
        std::printf("  %-34s %4d (reference %d, %+d)\n", task.c_str(), kept[task], want, kept[task] - want);
      }
      std::printf("matched %s: %zu demos (reference %d) from %zu episodes\n", reference.c_str(), capped.size(),
                  reference_total, selected.size());
      selected.swap(capped);
      run_names.swap(capped_runs);
    }
    const logger::DatasetStats stats = logger::WriteRobomimicHdf5(flags.Get("out", ""), selected, run_names);
    std::printf("wrote %s: %d demos, %lld samples\n", flags.Get("out", "").c_str(), stats.demos, stats.samples);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ems dataset: %s\n", error.what());
    return 2;
  }
}
