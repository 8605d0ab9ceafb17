// ems dataset build: LCM logs of runs -> a robomimic/LIBERO-layout HDF5 of demos.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "logger/episode_log.h"
#include "logger/hdf5_dataset.h"
#include "procs/flags.h"

namespace {
constexpr const char* kUsage = R"(usage: ems dataset build RUN_DIR|LOG... --out FILE.h5 [--keep success|all]

Reads each run's log.lcm (or a .lcm file given directly) with LCM's LogFile API and
writes every episode (--keep success: only successful ones, the default) as
data/demo_<i> in the robomimic / LIBERO layout: obs/agentview_rgb, obs/eye_in_hand_rgb,
obs/ee_pos, obs/ee_ori, obs/gripper_states, obs/joint_states, actions, rewards, dones,
with attributes task, instruction, seed, success, source_policy. A truncated log
converts what is complete; the report names the byte offset where reading stopped.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  try {
    procs::Flags flags(argc, argv, kUsage, {"out", "keep"}, {});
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
    const logger::DatasetStats stats = logger::WriteRobomimicHdf5(flags.Get("out", ""), selected, run_names);
    std::printf("wrote %s: %d demos, %lld samples\n", flags.Get("out", "").c_str(), stats.demos, stats.samples);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ems dataset: %s\n", error.what());
    return 2;
  }
}
