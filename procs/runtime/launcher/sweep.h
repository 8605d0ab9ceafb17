#pragma once
// A sweep: experiments crossed with a grid of overrides, each setting's trials split
// into shards (trial ranges), each shard one `ems launch` with its own run folder and
// its own LCM port. Backends run the shards: here (P at a time) or as one Slurm job
// array. The plan is data (sweep.json); a shard is done when its run folder says so.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "procs/runtime/launcher/shell.h"

namespace ems::launcher {

// One point of the sweep: an experiment file and the overrides that make it.
struct SweepSetting {
  std::string id;                 // "s00", "s01", ... in grid order
  std::string label;              // "fixed_switching switcher.every_k=2"
  std::string experiment;         // path of the experiment file
  std::vector<std::string> sets;  // key=value overrides: the sweep's own, then the grid's
};

// A contiguous range of trials of one setting (every task of it), seeds from seed_base.
struct SweepShard {
  std::string id;           // "s00_0"
  int setting = 0;          // index into SweepPlan::settings
  int first_trial = 0;      // of the setting's trials
  int trials = 0;           // per task
  long long seed_base = 0;  // = the sweep's seed_base + first_trial
  std::string run_dir;      // OUT/<setting id>/shard<j>
};

struct SlurmOptions {
  std::string partition;  // empty: the cluster's default
  int cpus_per_task = 2;
  std::string mem = "4G";
  std::string time = "01:00:00";
  int max_parallel = 0;                  // array throttle (%N); 0: no limit
  std::vector<std::string> sbatch_args;  // passed to sbatch as they are
};

struct SweepPlan {
  std::string name;
  std::string dir;               // the sweep's output folder
  int trials = 0;                // per task and setting
  long long seed_base = 100000;  // the evaluation seeds by default
  int shards_per_setting = 1;
  std::string backend = "local";  // local | slurm
  int parallel = 1;               // local: shards at a time
  SlurmOptions slurm;
  std::vector<SweepSetting> settings;
  std::vector<SweepShard> shards;
};

// Reads a sweep file and lays out its shards under `out_dir`. Every key is checked:
// unknown keys, an empty grid axis, trials < 1, shards outside 1..trials, an unknown
// backend are std::invalid_argument naming the file and key. Relative experiment
// paths are taken from the current folder.
SweepPlan LoadSweep(const std::string& path, const std::string& out_dir);

// The shard's command: bin_dir/ems_launch EXPERIMENT --out RUN_DIR --quiet --set ...,
// the setting's overrides first, the shard's trials and seed_base last (so they win).
std::vector<std::string> ShardCommand(const SweepPlan& plan, const SweepShard& shard, const std::string& bin_dir);

// A shell line that runs `command` (already quoted) in a private network namespace with a
// multicast route on its loopback when this host has no route for the LCM group, else
// as it is. Every shard is its own process set, so nothing of it needs another's network.
std::string WithMulticastRoute(const std::string& command);

// A shard is complete when its run folder holds results.json and the runner's
// progress file lists every planned episode as finished.
bool ShardComplete(const SweepShard& shard);

// sweep.json: the plan (settings, shards, run folders, commands), which `ems analyze`
// reads to group the shards back into settings.
nlohmann::json SweepJson(const SweepPlan& plan, const std::string& bin_dir);

// The sbatch script of one job array over `shards` (indices into plan.shards): array
// task i runs the i-th listed shard's command, with its output in
// DIR/slurm/<shard id>.out.
std::string SlurmArrayScript(const SweepPlan& plan, const std::vector<int>& shards, const std::string& bin_dir);

// sbatch's arguments for that script (array range with the throttle, resources,
// partition, the user's sbatch_args), without the script path.
std::vector<std::string> SbatchArguments(const SweepPlan& plan, size_t array_size);

}  // namespace ems::launcher
