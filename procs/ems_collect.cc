// ems collect: runs an experiment on training seeds, several process sets in parallel
// (each on its own port), until every task has N successful episodes (or the round
// limit), and writes collection.json naming the runs; `ems dataset build` then
// converts them (--keep success).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "procs/flags.h"
#include "procs/launcher/supervisor.h"

namespace {

constexpr const char* kUsage = R"(usage: ems collect EXPERIMENT.yaml --per-task N --out DIR [--keep success|all]
                   [--parallel P] [--seed-base S] [--max-rounds R] [--set key=value ...]

Runs the experiment with seeds from S (default 0; training seeds are below 100000,
evaluation seeds start at 100000) until each task has N kept episodes. Each round
runs P process sets side by side (default 1), each on its own LCM port, splitting
the missing episodes between them. Runs go to DIR/round<r>_set<p>/. --set overrides
the experiment; each round's own trials, seed_base and (after round 0) the tasks still
short are applied after them.

Exit status: 0 when every task has N kept episodes, 3 when the round limit came first
(the runs are still listed in DIR/collection.json), 2 on an error.
)";

constexpr int kExitIncomplete = 3;  // distinct from the ./ems wrapper's own failures (1)

}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  try {
    procs::Flags flags(argc, argv, kUsage, {"per-task", "out", "keep", "parallel", "seed-base", "max-rounds", "set"},
                       {});
    const std::vector<std::string> sets = flags.GetAll("set");
    if (flags.positional().size() != 1) throw std::invalid_argument("give one experiment file (see --help)");
    const std::string experiment = flags.positional()[0];
    const int per_task = flags.GetInt("per-task", 0);
    if (per_task < 1) throw std::invalid_argument("--per-task must be >= 1");
    const std::string out = flags.Get("out", "");
    if (out.empty()) throw std::invalid_argument("--out is required");
    const bool keep_all = flags.GetChoice("keep", "success", {"success", "all"}) == "all";
    const int parallel = std::max(1, flags.GetInt("parallel", 1));
    long long next_seed = flags.GetInt64("seed-base", 0);
    const int max_rounds = flags.GetInt("max-rounds", 4);
    const std::string bin = std::filesystem::canonical("/proc/self/exe").parent_path().string();
    std::filesystem::create_directories(out);

    std::map<std::string, int> kept;  // per task
    std::vector<std::string> tasks;
    nlohmann::json collection = {{"experiment", experiment}, {"per_task", per_task}, {"runs", nlohmann::json::array()}};
    for (int round = 0; round < max_rounds; ++round) {
      // Tasks still short of N, and how many episodes each needs.
      int missing = per_task;
      if (round > 0) {
        missing = 0;
        for (const std::string& task : tasks) missing = std::max(missing, per_task - kept[task]);
        if (missing == 0) break;
      }
      std::string task_list;
      if (round > 0) {
        for (const std::string& task : tasks) {
          if (kept[task] < per_task) task_list += (task_list.empty() ? "" : ", ") + task;
        }
      }
      const int trials_per_set = (missing + parallel - 1) / parallel;
      std::vector<std::pair<int, std::string>> running;
      for (int p = 0; p < parallel; ++p) {
        const std::string run_dir = out + "/round" + std::to_string(round) + "_set" + std::to_string(p);
        // The user's overrides first: the round's own trials, seeds and (after round 0)
        // tasks still short are applied last, so they win over a --set tasks=[...].
        std::vector<std::string> args = {bin + "/ems_launch", experiment, "--out", run_dir, "--quiet"};
        for (const std::string& set : sets) args.insert(args.end(), {"--set", set});
        args.insert(args.end(), {"--set", "trials=" + std::to_string(trials_per_set), "--set",
                                 "seed_base=" + std::to_string(next_seed)});
        if (!task_list.empty()) args.insert(args.end(), {"--set", "tasks=[" + task_list + "]"});
        next_seed += trials_per_set;
        std::printf("round %d set %d: %d trials per task from seed %lld -> %s\n", round, p, trials_per_set,
                    next_seed - trials_per_set, run_dir.c_str());
        std::fflush(stdout);
        running.emplace_back(launcher::SpawnCommand(args), run_dir);
      }
      for (const auto& [pid, run_dir] : running) {
        const int exit_code = launcher::WaitForExit(pid);
        std::ifstream in(run_dir + "/results.json");
        if (exit_code != 0 || !in) {
          throw std::runtime_error("the launcher failed for " + run_dir + " (see its *.stderr)");
        }
        const nlohmann::json results = nlohmann::json::parse(in);
        for (const auto& episode : results["episodes"]) {
          const std::string task = episode["task"];
          if (!kept.count(task)) tasks.push_back(task);
          kept[task] += keep_all || episode["success"].get<bool>();
        }
        collection["runs"].push_back(run_dir);
      }
    }
    collection["kept_per_task"] = kept;
    std::ofstream(out + "/collection.json") << collection.dump(2) << '\n';
    bool complete = true;
    for (const std::string& task : tasks) {
      std::printf("%-34s %d kept\n", task.c_str(), kept[task]);
      complete = complete && kept[task] >= per_task;
    }
    std::printf("%s; runs listed in %s/collection.json\n", complete ? "complete" : "INCOMPLETE", out.c_str());
    return complete ? 0 : kExitIncomplete;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ems collect: %s\n", error.what());
    return 2;
  }
}
