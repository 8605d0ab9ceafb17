#include "procs/runtime/launcher/sweep.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "analysis/run_results.h"

namespace ems::launcher {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void Refuse(const std::string& path, const std::string& key, const std::string& what) {
  throw std::invalid_argument(path + ": " + key + ": " + what);
}

// A YAML value as an override's right-hand side (flow style, so lists stay on one line).
std::string FlowText(const YAML::Node& value) {
  if (value.IsScalar()) return value.Scalar();
  YAML::Emitter out;
  out << YAML::Flow << value;
  return out.c_str();
}

int IntAt(const YAML::Node& node, const std::string& path, const std::string& key) {
  try {
    return node.as<int>();
  } catch (const YAML::Exception&) {
    Refuse(path, key, "expected an integer, got '" + FlowText(node) + "'");
  }
}

std::string StringAt(const YAML::Node& node, const std::string& path, const std::string& key) {
  if (!node.IsScalar()) Refuse(path, key, "expected a string");
  return node.Scalar();
}

std::vector<std::string> StringsAt(const YAML::Node& node, const std::string& path, const std::string& key) {
  if (!node.IsSequence()) Refuse(path, key, "expected a list");
  std::vector<std::string> out;
  for (const YAML::Node& item : node) out.push_back(StringAt(item, path, key));
  return out;
}

void CheckKeys(const YAML::Node& map, const std::set<std::string>& known, const std::string& path,
               const std::string& prefix) {
  if (!map.IsMap()) Refuse(path, prefix.empty() ? "(top level)" : prefix, "expected a mapping");
  for (const auto& item : map) {
    const std::string key = item.first.as<std::string>();
    if (!known.count(key)) Refuse(path, prefix + key, "unknown key");
  }
}

SlurmOptions ReadSlurm(const YAML::Node& node, const std::string& path) {
  SlurmOptions s;
  if (!node) return s;
  CheckKeys(node, {"partition", "cpus_per_task", "mem", "time", "max_parallel", "sbatch_args"}, path, "slurm.");
  if (node["partition"]) s.partition = StringAt(node["partition"], path, "slurm.partition");
  if (node["cpus_per_task"]) s.cpus_per_task = IntAt(node["cpus_per_task"], path, "slurm.cpus_per_task");
  if (node["mem"]) s.mem = StringAt(node["mem"], path, "slurm.mem");
  if (node["time"]) s.time = StringAt(node["time"], path, "slurm.time");
  if (node["max_parallel"]) s.max_parallel = IntAt(node["max_parallel"], path, "slurm.max_parallel");
  if (node["sbatch_args"]) s.sbatch_args = StringsAt(node["sbatch_args"], path, "slurm.sbatch_args");
  if (s.cpus_per_task < 1) Refuse(path, "slurm.cpus_per_task", "must be >= 1");
  if (s.max_parallel < 0) Refuse(path, "slurm.max_parallel", "must be >= 0");
  return s;
}

// Every combination of the grid's axes, the first axis varying slowest: each as the
// list of key=value overrides and its label.
std::vector<std::pair<std::vector<std::string>, std::string>> GridPoints(const YAML::Node& grid,
                                                                         const std::string& path) {
  std::vector<std::pair<std::vector<std::string>, std::string>> points = {{{}, ""}};
  if (!grid) return points;
  if (!grid.IsMap()) Refuse(path, "grid", "expected a mapping of override keys to lists of values");
  for (const auto& axis : grid) {
    const std::string key = axis.first.as<std::string>();
    if (!axis.second.IsSequence() || axis.second.size() == 0) Refuse(path, "grid." + key, "expected a non-empty list");
    std::vector<std::pair<std::vector<std::string>, std::string>> next;
    for (const auto& [sets, label] : points) {
      for (const YAML::Node& value : axis.second) {
        const std::string assignment = key + "=" + FlowText(value);
        std::vector<std::string> more = sets;
        more.push_back(assignment);
        next.emplace_back(more, label.empty() ? assignment : label + " " + assignment);
      }
    }
    points = std::move(next);
  }
  return points;
}

std::string SettingId(size_t index) {
  char id[16];
  std::snprintf(id, sizeof(id), "s%02zu", index);
  return id;
}

}  // namespace

SweepPlan LoadSweep(const std::string& path, const std::string& out_dir) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw std::invalid_argument("sweep file " + path + " cannot be read");
  } catch (const YAML::Exception& error) {
    throw std::invalid_argument(path + ": " + error.what());
  }
  CheckKeys(root,
            {"sweep", "experiment", "experiments", "trials", "seed_base", "shards", "set", "grid", "backend", "local",
             "slurm"},
            path, "");
  SweepPlan plan;
  plan.dir = fs::absolute(out_dir).lexically_normal().string();
  plan.name = root["sweep"] ? StringAt(root["sweep"], path, "sweep") : fs::path(path).stem().string();
  if (!root["trials"]) Refuse(path, "trials", "is required (trials per task and setting)");
  plan.trials = IntAt(root["trials"], path, "trials");
  if (plan.trials < 1) Refuse(path, "trials", "must be >= 1");
  if (root["seed_base"]) plan.seed_base = root["seed_base"].as<long long>();
  if (root["shards"]) plan.shards_per_setting = IntAt(root["shards"], path, "shards");
  if (plan.shards_per_setting < 1 || plan.shards_per_setting > plan.trials) {
    Refuse(path, "shards", "must be between 1 and trials (" + std::to_string(plan.trials) + ")");
  }
  if (root["backend"]) plan.backend = StringAt(root["backend"], path, "backend");
  if (plan.backend != "local" && plan.backend != "slurm") Refuse(path, "backend", "must be local or slurm");
  if (const YAML::Node local = root["local"]) {
    CheckKeys(local, {"parallel"}, path, "local.");
    if (local["parallel"]) plan.parallel = IntAt(local["parallel"], path, "local.parallel");
    if (plan.parallel < 1) Refuse(path, "local.parallel", "must be >= 1");
  }
  plan.slurm = ReadSlurm(root["slurm"], path);

  std::vector<std::string> experiments;
  if (root["experiment"] && root["experiments"])
    Refuse(path, "experiments", "give experiment or experiments, not both");
  if (root["experiment"]) experiments = {StringAt(root["experiment"], path, "experiment")};
  if (root["experiments"]) experiments = StringsAt(root["experiments"], path, "experiments");
  if (experiments.empty()) Refuse(path, "experiment", "is required");
  for (std::string& experiment : experiments) {
    if (!fs::exists(experiment)) Refuse(path, "experiment", experiment + " does not exist");
    experiment = fs::absolute(experiment).lexically_normal().string();
  }
  const std::vector<std::string> common =
      root["set"] ? StringsAt(root["set"], path, "set") : std::vector<std::string>{};
  for (const std::string& assignment : common) {
    if (assignment.find('=') == std::string::npos) Refuse(path, "set", "'" + assignment + "' is not key=value");
  }
  const auto points = GridPoints(root["grid"], path);
  for (const std::string& experiment : experiments) {
    for (const auto& [sets, label] : points) {
      SweepSetting setting;
      setting.id = SettingId(plan.settings.size());
      setting.experiment = experiment;
      setting.label = fs::path(experiment).stem().string() + (label.empty() ? "" : " " + label);
      setting.sets = common;
      setting.sets.insert(setting.sets.end(), sets.begin(), sets.end());
      plan.settings.push_back(setting);
    }
  }
  for (size_t s = 0; s < plan.settings.size(); ++s) {
    for (int j = 0; j < plan.shards_per_setting; ++j) {
      SweepShard shard;
      shard.setting = static_cast<int>(s);
      shard.id = plan.settings[s].id + "_" + std::to_string(j);
      shard.first_trial = j * plan.trials / plan.shards_per_setting;
      shard.trials = (j + 1) * plan.trials / plan.shards_per_setting - shard.first_trial;
      shard.seed_base = plan.seed_base + shard.first_trial;
      shard.run_dir = (fs::path(plan.dir) / plan.settings[s].id / ("shard" + std::to_string(j))).string();
      plan.shards.push_back(shard);
    }
  }
  return plan;
}

std::vector<std::string> ShardCommand(const SweepPlan& plan, const SweepShard& shard, const std::string& bin_dir) {
  const SweepSetting& setting = plan.settings.at(shard.setting);
  std::vector<std::string> argv = {bin_dir + "/ems_launch", setting.experiment, "--out", shard.run_dir, "--quiet"};
  for (const std::string& assignment : setting.sets) argv.insert(argv.end(), {"--set", assignment});
  argv.insert(argv.end(), {"--set", "trials=" + std::to_string(shard.trials), "--set",
                           "seed_base=" + std::to_string(shard.seed_base)});
  return argv;
}

std::string WithMulticastRoute(const std::string& command) {
  return "if ip route get 239.255.76.67 >/dev/null 2>&1; then " + command + "; else unshare -n bash -c " +
         ShellQuote("ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && " +
                    command) +
         "; fi";
}

bool ShardComplete(const SweepShard& shard) {
  const fs::path dir(shard.run_dir);
  const fs::path progress_path = dir / analysis::kRunnerProgressFile;
  if (!fs::exists(dir / "results.json") || !fs::exists(progress_path)) return false;
  try {
    const analysis::RunnerProgress progress = analysis::ReadRunnerProgress(progress_path.string());
    return progress.episodes.size() == progress.plan.size() && !progress.plan.empty();
  } catch (const std::runtime_error&) {
    return false;  // not a progress file: not done
  }
}

nlohmann::json SweepJson(const SweepPlan& plan, const std::string& bin_dir) {
  nlohmann::json settings = nlohmann::json::array(), shards = nlohmann::json::array();
  for (const SweepSetting& s : plan.settings) {
    settings.push_back({{"id", s.id}, {"label", s.label}, {"experiment", s.experiment}, {"set", s.sets}});
  }
  for (const SweepShard& s : plan.shards) {
    shards.push_back({{"id", s.id},
                      {"setting", plan.settings[s.setting].id},
                      {"first_trial", s.first_trial},
                      {"trials", s.trials},
                      {"seed_base", s.seed_base},
                      {"run_dir", s.run_dir},
                      {"command", ShardCommand(plan, s, bin_dir)}});
  }
  return {{"sweep", plan.name},          {"trials", plan.trials},
          {"seed_base", plan.seed_base}, {"shards_per_setting", plan.shards_per_setting},
          {"settings", settings},        {"shards", shards}};
}

std::string SlurmArrayScript(const SweepPlan& plan, const std::vector<int>& shards, const std::string& bin_dir) {
  std::string script = "#!/bin/bash\n# ems sweep " + plan.name + ": array task i runs the i-th shard below (" +
                       plan.dir +
                       "/sweep.json has the plan). Generated; re-running ems sweep rewrites it.\n"
                       "set -euo pipefail\ncd " +
                       ShellQuote(fs::current_path().string()) + "\nshards=(";
  std::string commands = "commands=(\n";
  for (const int index : shards) {
    const SweepShard& shard = plan.shards.at(index);
    script += " " + shard.id;
    commands += "  " + ShellQuote(WithMulticastRoute(ShellLine(ShardCommand(plan, shard, bin_dir)))) + "\n";
  }
  script += ")\n" + commands + ")\n";
  script +=
      "shard=${shards[$SLURM_ARRAY_TASK_ID]}\n"
      "exec > " +
      ShellQuote(plan.dir + "/slurm/") +
      "\"$shard.out\" 2>&1\n"
      "echo \"shard $shard on $(hostname) (job ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID})\"\n"
      "eval \"${commands[$SLURM_ARRAY_TASK_ID]}\"\n";
  return script;
}

std::vector<std::string> SbatchArguments(const SweepPlan& plan, size_t array_size) {
  std::string array = "0-" + std::to_string(array_size - 1);
  if (plan.slurm.max_parallel > 0) array += "%" + std::to_string(plan.slurm.max_parallel);
  std::vector<std::string> args = {"--parsable",
                                   "--job-name=ems-" + plan.name,
                                   "--array=" + array,
                                   "--cpus-per-task=" + std::to_string(plan.slurm.cpus_per_task),
                                   "--mem=" + plan.slurm.mem,
                                   "--time=" + plan.slurm.time,
                                   "--output=" + plan.dir + "/slurm/array_%A_%a.out"};
  if (!plan.slurm.partition.empty()) args.push_back("--partition=" + plan.slurm.partition);
  args.insert(args.end(), plan.slurm.sbatch_args.begin(), plan.slurm.sbatch_args.end());
  return args;
}

}  // namespace ems::launcher
