// ems sweep: experiments crossed with a grid of overrides, split into shards (trial
// ranges), each shard one `ems launch` on its own LCM port; run here, P at a time, or as
// one Slurm job array. Re-running skips the shards whose run folder is complete.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "procs/runtime/flags.h"
#include "procs/runtime/launcher/experiment.h"
#include "procs/runtime/launcher/supervisor.h"
#include "procs/runtime/launcher/sweep.h"

namespace {

constexpr const char* kUsage = R"(usage: ems sweep SWEEP.yaml --out DIR [--backend local|slurm] [--parallel P]
                 [--only SHARD,...] [--no-wait] [--dry-run]

A sweep file names an experiment (or several), a grid of --set overrides crossed with
each other, the trials per task, and how many shards (trial ranges) each setting is cut
into:
  sweep: fixed_k
  experiment: experiments/fixed_switching.yaml   # or experiments: [a.yaml, b.yaml]
  trials: 2                   # per task and setting
  seed_base: 100000           # default: the evaluation seeds
  shards: 1                   # per setting
  set: [log.cameras=false]    # every setting
  grid: {switcher.every_k: [2, 4, 6, 8]}
  backend: local              # local (default) or slurm
  local: {parallel: 2}
  slurm: {partition: "", cpus_per_task: 2, mem: 4G, time: "01:00:00", max_parallel: 0, sbatch_args: []}
Each shard is `ems launch` with its own run folder DIR/<setting>/shard<j> and its own free
LCM port with TTL 0, whichever node runs it. DIR/sweep.json is the plan; `ems analyze DIR`
groups the shards back into one row per setting.
  --backend local   shards run on this machine, P at a time (--parallel, else local.parallel)
  --backend slurm   one `sbatch --array` job, one array task per shard still to run; waits
                    for it (squeue) unless --no-wait; the repository and DIR must be on a file
                    system every node sees
  --only A,B        run just these shards (e.g. failed ones), complete or not
  --dry-run         write sweep.json (and the Slurm script) and print the plan, run nothing
Complete shards are skipped; an incomplete one is moved aside to <run folder>.attempt<k>
and run again. Exit status: 0 when every shard is complete, 1 when some failed (listed,
with the end of their stderr), 2 on a bad sweep file or flag.
)";

namespace fs = std::filesystem;
using ems::launcher::SweepPlan;
using ems::launcher::SweepShard;

// A run folder left by an earlier, unfinished attempt goes aside, not away.
void MoveAside(const SweepShard& shard) {
  if (!fs::exists(shard.run_dir)) return;
  for (int k = 1;; ++k) {
    const std::string aside = shard.run_dir + ".attempt" + std::to_string(k);
    if (!fs::exists(aside)) {
      fs::rename(shard.run_dir, aside);
      std::printf("%s: an unfinished run folder moved to %s\n", shard.id.c_str(), aside.c_str());
      return;
    }
  }
}

void RunLocal(const SweepPlan& plan, const std::vector<int>& todo, int parallel, const std::string& bin) {
  std::vector<std::pair<pid_t, int>> running;
  size_t next = 0;
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < parallel) {
      const SweepShard& shard = plan.shards[todo[next]];
      fs::create_directories(fs::path(shard.run_dir).parent_path());
      const std::string output = plan.dir + "/local/" + shard.id + ".out";
      std::printf("%s: %s, %d trials per task from seed %lld\n", shard.id.c_str(),
                  plan.settings[shard.setting].label.c_str(), shard.trials, shard.seed_base);
      std::fflush(stdout);
      const std::string line = ems::launcher::ShellLine(ems::launcher::ShardCommand(plan, shard, bin));
      running.emplace_back(
          ems::launcher::SpawnCommand({"/bin/bash", "-c", ems::launcher::WithMulticastRoute(line)}, output),
          todo[next]);
      ++next;
    }
    // Whichever shard ends first frees its slot (the shards are this process's only children).
    int raw = 0;
    const pid_t pid = waitpid(-1, &raw, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("waitpid failed while shards were running");
    }
    const auto done = std::find_if(running.begin(), running.end(), [&](const auto& r) { return r.first == pid; });
    if (done == running.end()) continue;
    const int index = done->second;
    running.erase(done);
    const int code = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    std::printf("%s: ems launch exited %d\n", plan.shards[index].id.c_str(), code);
    std::fflush(stdout);
  }
}

void RunSlurm(const SweepPlan& plan, const std::vector<int>& todo, const std::string& bin, bool wait) {
  const std::string script_path = plan.dir + "/slurm/array.sh";
  std::ofstream(script_path) << ems::launcher::SlurmArrayScript(plan, todo, bin);
  fs::permissions(script_path, fs::perms::owner_all, fs::perm_options::add);
  std::string command = "sbatch";
  for (const std::string& arg : ems::launcher::SbatchArguments(plan, todo.size())) {
    command += " " + ems::launcher::ShellQuote(arg);
  }
  command += " " + ems::launcher::ShellQuote(script_path) + " 2>&1";
  int status = 0;
  std::string job = ems::launcher::CommandOutput(command, &status);
  while (!job.empty() && (job.back() == '\n' || job.back() == ' ')) job.pop_back();
  if (status != 0) throw std::runtime_error("sbatch failed (" + std::to_string(status) + "): " + job);
  job = job.substr(0, job.find(';'));  // --parsable: "jobid[;cluster]"
  std::ofstream(plan.dir + "/slurm/job_id.txt") << job << "\n";
  std::printf("submitted Slurm job array %s: %zu shards (%s)\n", job.c_str(), todo.size(), script_path.c_str());
  std::fflush(stdout);
  if (!wait) return;
  // squeue lists the array's pending and running tasks; empty once every one has left,
  // or "Invalid job id" once slurmctld has forgotten the job (MinJobAge after its end).
  int errors = 0;
  for (;;) {
    const std::string listed = ems::launcher::CommandOutput("squeue -h -j " + job + " -o %i 2>&1", &status);
    if (status == 0 && listed.find_first_not_of(" \n") == std::string::npos) break;
    if (status != 0 && listed.find("Invalid job id") != std::string::npos) break;
    if (status != 0 && ++errors >= 30) throw std::runtime_error("squeue keeps failing: " + listed);
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
  std::printf("Slurm job array %s finished\n", job.c_str());
}

// Every setting must load as an experiment before any shard starts.
void ValidateSettings(const SweepPlan& plan, const std::string& bin) {
  for (const ems::launcher::SweepSetting& setting : plan.settings) {
    try {
      ems::launcher::LoadExperiment(setting.experiment, setting.sets, bin, plan.dir + "/validate",
                                    "udpm://239.255.76.67:7667?ttl=0", fs::current_path().string());
    } catch (const std::exception& error) {
      throw std::invalid_argument("setting " + setting.id + " (" + setting.label + "): " + error.what());
    }
  }
}

// The shards to run: those --only names (each must exist), else every incomplete one.
std::vector<int> ShardsToRun(const SweepPlan& plan, const std::vector<std::string>& only_ids) {
  const std::set<std::string> only(only_ids.begin(), only_ids.end());
  for (const std::string& id : only) {
    bool known = false;
    for (const SweepShard& shard : plan.shards) known = known || shard.id == id;
    if (!known) throw std::invalid_argument("--only: no shard '" + id + "' in this sweep");
  }
  std::vector<int> todo;
  for (size_t i = 0; i < plan.shards.size(); ++i) {
    const SweepShard& shard = plan.shards[i];
    if (!only.empty() && !only.count(shard.id)) continue;
    if (only.empty() && ems::launcher::ShardComplete(shard)) {
      std::printf("%s: complete, skipped\n", shard.id.c_str());
      continue;
    }
    todo.push_back(static_cast<int>(i));
  }
  return todo;
}

// status.json and the summary, each failed shard's output tail. The exit code.
int ReportShards(const SweepPlan& plan, double wall_s, const std::string& sweep_file, const std::string& out) {
  nlohmann::json status = {{"backend", plan.backend},
                           {"wall_s", wall_s},
                           {"complete", nlohmann::json::array()},
                           {"failed", nlohmann::json::array()}};
  for (const SweepShard& shard : plan.shards) {
    status[ems::launcher::ShardComplete(shard) ? "complete" : "failed"].push_back(shard.id);
  }
  std::ofstream(plan.dir + "/status.json") << status.dump(2) << "\n";
  std::printf("%zu of %zu shards complete in %.1f s wall (%s)\n", status["complete"].size(), plan.shards.size(), wall_s,
              plan.backend.c_str());
  for (const std::string id : status["failed"]) {
    const fs::path output = fs::path(plan.dir) / plan.backend / (id + ".out");
    std::printf("  FAILED %s (%s):\n%s", id.c_str(), output.c_str(),
                ems::launcher::FileTail(output.string(), 8).c_str());
  }
  if (!status["failed"].empty()) {
    std::printf("re-run the failed ones alone: ems sweep %s --out %s --only <ids>\n", sweep_file.c_str(), out.c_str());
    return 1;
  }
  std::printf("merge: ems analyze %s\n", out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  return ems::procs::RunTool("ems sweep", [&] {
    procs::Flags flags(argc, argv, kUsage, {"out", "backend", "parallel", "only"}, {"no-wait", "dry-run"});
    if (flags.positional().size() != 1) throw std::invalid_argument("give one sweep file (see --help)");
    const std::string out = flags.Get("out", "");
    if (out.empty()) throw std::invalid_argument("--out is required");
    SweepPlan plan = launcher::LoadSweep(flags.positional()[0], out);
    plan.backend = flags.GetChoice("backend", plan.backend, {"local", "slurm"});
    if (flags.Has("parallel")) plan.parallel = flags.GetInt("parallel", plan.parallel);
    if (plan.parallel < 1) throw std::invalid_argument("--parallel must be >= 1");
    const std::string bin = fs::canonical("/proc/self/exe").parent_path().string();
    ValidateSettings(plan, bin);
    // --only ids are checked before anything is written.
    const std::vector<int> todo = ShardsToRun(plan, flags.GetList("only", {}));
    fs::create_directories(plan.dir + "/" + plan.backend);
    std::ofstream(plan.dir + "/sweep.json") << launcher::SweepJson(plan, bin).dump(2) << "\n";
    std::printf("sweep %s: %zu settings x %d shards, %d trials per task each; %zu shards to run (%s)\n",
                plan.name.c_str(), plan.settings.size(), plan.shards_per_setting, plan.trials, todo.size(),
                plan.backend.c_str());
    for (const launcher::SweepSetting& setting : plan.settings) {
      std::printf("  %s  %s\n", setting.id.c_str(), setting.label.c_str());
    }
    if (flags.Has("dry-run")) {
      if (plan.backend == "slurm" && !todo.empty()) {
        std::ofstream(plan.dir + "/slurm/array.sh") << launcher::SlurmArrayScript(plan, todo, bin);
      }
      return 0;
    }
    for (const int i : todo) MoveAside(plan.shards[i]);
    const auto start = std::chrono::steady_clock::now();
    if (!todo.empty()) {
      if (plan.backend == "local") {
        RunLocal(plan, todo, plan.parallel, bin);
      } else {
        RunSlurm(plan, todo, bin, !flags.Has("no-wait"));
        if (flags.Has("no-wait")) return 0;
      }
    }
    const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return ReportShards(plan, wall_s, flags.positional()[0], out);
  });
}
