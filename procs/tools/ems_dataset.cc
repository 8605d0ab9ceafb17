// ems dataset build: LCM logs of runs -> a robomimic/LIBERO-layout HDF5 of demos.
// ems dataset relabel: the same, with every tick's action replaced by a teacher's (DAgger).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "learning/relabel.h"
#include "logger/episode_log.h"
#include "logger/hdf5_dataset.h"
#include "procs/runtime/flags.h"

namespace {
constexpr const char* kUsage = R"(usage: ems dataset build RUN_DIR|LOG... --out FILE.h5 [--keep success|all]
                         [--match-counts REFERENCE.h5 | --per-task N]

Reads each run's log.lcm (or a .lcm file given directly) with LCM's LogFile API and
writes every episode (--keep success: only successful ones, the default) as
data/demo_<i> in the robomimic / LIBERO layout: obs/agentview_rgb, obs/eye_in_hand_rgb,
obs/ee_pos, obs/ee_ori, obs/gripper_states, obs/joint_states, actions, rewards, dones,
with attributes task, instruction, seed, success, source_policy. When the log has
SIM_STATE, obs/goal_object_pos and obs/goal_destination_pos hold the world positions
of the task's goal object and destination at every tick: training targets for an
auxiliary loss (ems train --aux-weight), never a policy input. A truncated log
converts what is complete; the report names the byte offset where reading stopped.

--match-counts gives the output REFERENCE.h5's demo count: each task keeps at most as
many episodes as REFERENCE.h5 has demos of that task (the first ones in input order);
a task that falls short is filled from the other tasks' remaining episodes, one per
task in turn, and the report lists each task's count against the reference. Stage II
gets the demo count of Stage I this way. --per-task N keeps the first N admitted
episodes of each task in input order (the paper's 50 demonstrations per task from a
larger collection).

usage: ems dataset relabel RUN_DIR|LOG... --teacher expert|MODEL_DIR --out FILE.h5
                           [--keep all|success]
DAgger: the same layout, but every tick's action is the teacher's action for that
tick's logged observation (row 0 of its chunk): the expert set to the logged SIM_STATE
with its planner's phase re-derived from the world at every tick (its own actions were
never executed, so its grasp and release timers must not run on as if they had been),
or a model on the logged views, robot state and instruction. The states stay
the ones the logged policy visited; --keep defaults to all (failures are the states a
learner most needs labelled). Needs logs with camera views and SIM_STATE.
)";
// One input's log read, its per-log line printed; calls take(episode) for each complete
// episode that --keep admits. Only this log's episodes are in memory.
template <typename Take>
void ScanInput(const std::string& input, bool keep_all, bool report, Take take) {
  const std::filesystem::path path =
      std::filesystem::is_directory(input) ? std::filesystem::path(input) / "log.lcm" : std::filesystem::path(input);
  const ems::logger::EpisodeLog log = ems::logger::ReadEpisodes(path.string());
  int kept = 0, incomplete = 0;
  for (const ems::logger::EpisodeRecordLog& e : log.episodes) {
    const std::string why = ems::logger::WhyNotConvertible(e);
    if (!why.empty()) {
      if (report)
        std::printf("  %s: episode %lld %s\n", path.c_str(), static_cast<long long>(e.episode_id), why.c_str());
      ++incomplete;
      continue;
    }
    if (!keep_all && !e.success) continue;
    take(e);
    ++kept;
  }
  if (!report) return;
  std::printf("%s: %zu episodes, %d kept, %d incomplete%s\n", path.c_str(), log.episodes.size(), kept, incomplete,
              log.summary.complete ? ""
                                   : (", log truncated: read " + std::to_string(log.summary.bytes_read) + " of " +
                                      std::to_string(log.summary.file_bytes) + " bytes")
                                         .c_str());
  std::fflush(stdout);
}

// A dataset without a demo is no result: say why it is empty and leave no file.
void RequireDemos(const ems::logger::DatasetStats& stats, const std::string& out) {
  if (stats.demos > 0) return;
  std::filesystem::remove(out);
  throw std::runtime_error("no demo written (" + out + " removed): every episode was skipped; logs recorded with " +
                           "log.cameras=false have no camera views, and --keep success skips failed episodes");
}

using namespace ems;

std::string RunName(const std::string& input) { return std::filesystem::path(input).filename().string(); }

void PrintWritten(const logger::DatasetStats& stats, const std::string& out) {
  RequireDemos(stats, out);
  std::printf("wrote %s: %d demos, %lld samples\n", out.c_str(), stats.demos, stats.samples);
}

// relabel: every kept episode's states with the teacher's actions.
void Relabel(const procs::Flags& flags, const std::vector<std::string>& inputs, bool keep_all, const std::string& out) {
  if (!flags.Has("teacher")) throw std::invalid_argument("relabel needs --teacher expert|MODEL_DIR");
  if (flags.Has("match-counts")) throw std::invalid_argument("relabel does not take --match-counts");
  const std::unique_ptr<learning::Policy> teacher = learning::MakeTeacher(flags.Get("teacher", ""));
  learning::GoalPositionLabeler goals;  // obs/goal_*_pos from SIM_STATE, for auxiliary losses
  logger::RobomimicWriter writer(out);
  learning::RelabelStats total;
  double change_sum = 0;
  for (const std::string& input : inputs) {
    ScanInput(input, keep_all, true, [&](const logger::EpisodeRecordLog& logged) {
      logger::EpisodeRecordLog e = logged;
      const learning::RelabelStats stats = learning::RelabelEpisode(e, *teacher);
      total.ticks += stats.ticks;
      total.changed += stats.changed;
      change_sum += stats.mean_abs_change * stats.ticks;
      const std::string visited = e.source_fast.empty() ? e.source_slow : e.source_fast;
      e.source_slow.clear();
      e.source_fast = "labels: " + teacher->description() + "; states: " + visited;
      writer.Add(e, RunName(input), goals.Series(e));
    });
  }
  const logger::DatasetStats stats = writer.Finish();
  std::printf("relabelled %lld ticks with %s: %lld changed, mean |change| %.4f per entry\n", total.ticks,
              teacher->description().c_str(), total.changed, total.ticks ? change_sum / total.ticks : 0.0);
  PrintWritten(stats, out);
}

// build: every kept episode, or at most --per-task of each task.
void Build(const procs::Flags& flags, const std::vector<std::string>& inputs, bool keep_all, const std::string& out) {
  const int per_task = flags.GetInt("per-task", -1);
  if (flags.Has("per-task") && per_task < 1) throw std::invalid_argument("--per-task must be >= 1");
  learning::GoalPositionLabeler goals;
  std::map<std::string, int> kept;
  logger::RobomimicWriter writer(out);
  for (const std::string& input : inputs) {
    ScanInput(input, keep_all, true, [&](const logger::EpisodeRecordLog& e) {
      if (per_task > 0 && kept[e.task] >= per_task) return;
      ++kept[e.task];
      writer.Add(e, RunName(input), goals.Series(e));
    });
  }
  if (per_task > 0) {
    for (const auto& [task, n] : kept) std::printf("  %-34s %4d%s\n", task.c_str(), n, n < per_task ? " (short)" : "");
  }
  PrintWritten(writer.Finish(), out);
}

// The episodes --match-counts admits, in the order read: their tasks, inputs and seeds.
struct Admitted {
  std::vector<std::string> tasks;
  std::vector<size_t> input_of;
  std::map<std::pair<std::string, int64_t>, int> seen;  // (task, seed) of admitted episodes
};

void PrintMatch(const Admitted& admitted, const std::vector<size_t>& picked, const std::map<std::string, int>& caps,
                const std::string& reference) {
  std::map<std::string, int> kept, dropped;
  for (size_t k : picked) ++kept[admitted.tasks[k]];
  for (const std::string& task : admitted.tasks) dropped[task] += !caps.count(task);
  int reference_total = 0;
  for (const auto& [task, want] : caps) {
    reference_total += want;
    std::printf("  %-34s %4d (reference %d, %+d)\n", task.c_str(), kept[task], want, kept[task] - want);
  }
  for (const auto& [task, n] : dropped) {
    if (n > 0) std::printf("  %-34s %4d episodes dropped: not in the reference\n", task.c_str(), n);
  }
  for (const auto& [key, n] : admitted.seen) {
    if (n > 1) {
      std::printf("  warning: %s seed %lld admitted %d times\n", key.first.c_str(), static_cast<long long>(key.second),
                  n);
    }
  }
  std::printf("matched %s: %zu demos (reference %d) from %zu episodes\n", reference.c_str(), picked.size(),
              reference_total, admitted.tasks.size());
}

// --match-counts: a first pass lists the admitted episodes, MatchCounts picks among
// them, a second pass writes the picked ones (logs are read twice, one at a time).
void BuildMatchingCounts(const procs::Flags& flags, const std::vector<std::string>& inputs, bool keep_all,
                         const std::string& out) {
  const std::string reference = flags.Get("match-counts", "");
  const std::map<std::string, int> caps = logger::DemoCountsPerTask(reference);
  if (caps.empty()) throw std::runtime_error("reference dataset " + reference + " has no demos");
  Admitted admitted;
  for (size_t i = 0; i < inputs.size(); ++i) {
    ScanInput(inputs[i], keep_all, true, [&](const logger::EpisodeRecordLog& e) {
      admitted.tasks.push_back(e.task);
      admitted.input_of.push_back(i);
      ++admitted.seen[{e.task, e.seed}];
    });
  }
  const std::vector<size_t> picked = logger::MatchCounts(admitted.tasks, caps);
  PrintMatch(admitted, picked, caps, reference);
  const std::vector<std::vector<size_t>> local = logger::SplitByInput(picked, admitted.input_of, inputs.size());
  learning::GoalPositionLabeler goals;
  logger::RobomimicWriter writer(out);
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (local[i].empty()) continue;
    size_t seen = 0, next = 0;  // this input's admitted episodes so far; next local pick
    ScanInput(inputs[i], keep_all, false, [&](const logger::EpisodeRecordLog& e) {
      if (next < local[i].size() && local[i][next] == seen) {
        writer.Add(e, RunName(inputs[i]), goals.Series(e));
        ++next;
      }
      ++seen;
    });
    if (next != local[i].size()) {
      throw std::runtime_error(inputs[i] + " read differently the second time (changed while building?)");
    }
  }
  PrintWritten(writer.Finish(), out);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  return ems::procs::RunMain("ems dataset", [&] {
    procs::Flags flags(argc, argv, kUsage, {"out", "keep", "match-counts", "teacher", "per-task"}, {});
    std::vector<std::string> inputs = flags.positional();
    const bool relabel = !inputs.empty() && inputs.front() == "relabel";
    if (!inputs.empty() && (inputs.front() == "build" || relabel)) inputs.erase(inputs.begin());
    if (inputs.empty() || !flags.Has("out")) throw std::invalid_argument("need RUN_DIR... and --out (see --help)");
    const bool keep_all = flags.GetChoice("keep", relabel ? "all" : "success", {"success", "all"}) == "all";
    const std::string out = flags.Get("out", "");
    if (relabel) {
      Relabel(flags, inputs, keep_all, out);
    } else if (flags.Has("per-task") && flags.Has("match-counts")) {
      throw std::invalid_argument("--per-task and --match-counts exclude each other");
    } else if (flags.Has("match-counts")) {
      BuildMatchingCounts(flags, inputs, keep_all, out);
    } else {
      Build(flags, inputs, keep_all, out);
    }
    return 0;
  });
}
