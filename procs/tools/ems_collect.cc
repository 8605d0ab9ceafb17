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

#include "procs/runtime/flags.h"
#include "procs/runtime/launcher/supervisor.h"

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

// A collection in progress: what each round runs and what has been kept so far.
struct Collection {
  std::string experiment, out, bin;
  std::vector<std::string> sets;  // the user's --set overrides
  int per_task = 0, parallel = 1;
  bool keep_all = false;
  long long next_seed = 0;
  std::map<std::string, int> kept;  // per task
  std::vector<std::string> tasks;   // in the order first seen
  nlohmann::json runs = nlohmann::json::array();
};

// How many more episodes the shortest task needs, and (after round 0) the tasks still short.
int Missing(const Collection& c, int round, std::string* task_list) {
  if (round == 0) return c.per_task;
  int missing = 0;
  for (const std::string& task : c.tasks) {
    missing = std::max(missing, c.per_task - c.kept.at(task));
    if (c.kept.at(task) < c.per_task) *task_list += (task_list->empty() ? "" : ", ") + task;
  }
  return missing;
}

// One round: P process sets side by side, then their episodes counted. Throws when a
// launcher fails.
void RunRound(Collection& c, int round, int missing, const std::string& task_list) {
  const int trials_per_set = (missing + c.parallel - 1) / c.parallel;
  std::vector<std::pair<int, std::string>> running;
  for (int p = 0; p < c.parallel; ++p) {
    const std::string run_dir = c.out + "/round" + std::to_string(round) + "_set" + std::to_string(p);
    // The user's overrides first: the round's own trials, seeds and (after round 0)
    // tasks still short are applied last, so they win over a --set tasks=[...].
    std::vector<std::string> args = {c.bin + "/ems_launch", c.experiment, "--out", run_dir, "--quiet"};
    for (const std::string& set : c.sets) args.insert(args.end(), {"--set", set});
    args.insert(args.end(), {"--set", "trials=" + std::to_string(trials_per_set), "--set",
                             "seed_base=" + std::to_string(c.next_seed)});
    if (!task_list.empty()) args.insert(args.end(), {"--set", "tasks=[" + task_list + "]"});
    c.next_seed += trials_per_set;
    std::printf("round %d set %d: %d trials per task from seed %lld -> %s\n", round, p, trials_per_set,
                c.next_seed - trials_per_set, run_dir.c_str());
    std::fflush(stdout);
    running.emplace_back(ems::launcher::SpawnCommand(args), run_dir);
  }
  for (const auto& [pid, run_dir] : running) {
    const int exit_code = ems::launcher::WaitForExit(pid);
    std::ifstream in(run_dir + "/results.json");
    if (exit_code != 0 || !in) throw std::runtime_error("the launcher failed for " + run_dir + " (see its *.stderr)");
    const nlohmann::json results = nlohmann::json::parse(in);
    for (const auto& episode : results["episodes"]) {
      const std::string task = episode["task"];
      if (!c.kept.count(task)) c.tasks.push_back(task);
      c.kept[task] += c.keep_all || episode["success"].get<bool>();
    }
    c.runs.push_back(run_dir);
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  return ems::procs::RunMain("ems collect", [&] {
    procs::Flags flags(argc, argv, kUsage, {"per-task", "out", "keep", "parallel", "seed-base", "max-rounds", "set"},
                       {});
    Collection c;
    c.sets = flags.GetAll("set");
    if (flags.positional().size() != 1) throw std::invalid_argument("give one experiment file (see --help)");
    c.experiment = flags.positional()[0];
    c.per_task = flags.GetInt("per-task", 0);
    if (c.per_task < 1) throw std::invalid_argument("--per-task must be >= 1");
    c.out = flags.Get("out", "");
    if (c.out.empty()) throw std::invalid_argument("--out is required");
    c.keep_all = flags.GetChoice("keep", "success", {"success", "all"}) == "all";
    c.parallel = std::max(1, flags.GetInt("parallel", 1));
    c.next_seed = flags.GetInt64("seed-base", 0);
    const int max_rounds = flags.GetInt("max-rounds", 4);
    c.bin = std::filesystem::canonical("/proc/self/exe").parent_path().string();
    std::filesystem::create_directories(c.out);
    for (int round = 0; round < max_rounds; ++round) {
      std::string task_list;
      const int missing = Missing(c, round, &task_list);
      if (missing == 0) break;
      RunRound(c, round, missing, task_list);
    }
    const nlohmann::json collection = {
        {"experiment", c.experiment}, {"per_task", c.per_task}, {"runs", c.runs}, {"kept_per_task", c.kept}};
    std::ofstream(c.out + "/collection.json") << collection.dump(2) << '\n';
    bool complete = true;
    for (const std::string& task : c.tasks) {
      std::printf("%-34s %d kept\n", task.c_str(), c.kept[task]);
      complete = complete && c.kept[task] >= c.per_task;
    }
    std::printf("%s; runs listed in %s/collection.json\n", complete ? "complete" : "INCOMPLETE", c.out.c_str());
    return complete ? 0 : kExitIncomplete;
  });
}
