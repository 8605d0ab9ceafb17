// ems train switcher: Stage III. Offline IQL from a transitions file, or online DQN
// by running process sets whose switcher learns as it acts.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "learning/model_manifest.h"
#include "learning/rl/iql_training.h"
#include "learning/rl/online_dqn.h"
#include "learning/provenance.h"
#include "learning/rl/switcher_model.h"
#include "learning/rl/transition_log.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/launcher/experiment.h"
#include "procs/runtime/launcher/supervisor.h"
#include "sim/task.h"

namespace {

constexpr const char* kUsage = R"(usage:
  ems train switcher --algo iql --data FILE.h5 --out DIR [--steps N] [--config IQL.json]
                     [--checkpoint-every N] [--seed S] [--resume]
  ems train switcher --algo dqn EXPERIMENT.yaml --episodes N --out DIR [--config DQN.json]
                     [--seed-base S] [--set key=value ...] [--resume]

iql: trains IQL (learning/rl/iql.h; tau 0.7, beta 3, clip 100, gamma 0.99, 64x64) on the
  transitions of `ems dataset transitions` for --steps gradient steps (default 20000),
  checkpointing DIR/checkpoint.json every --checkpoint-every steps (default 2000).
  --config: JSON of IqlConfig fields (hidden, expectile, beta, advantage_clip, gamma,
  polyak, learning_rate, batch_size, seed, normalise_advantages: weight by the batch's
  standardised advantages, extraction: awr | greedy-q).
dqn: runs the experiment as process sets with `switcher: {kind: dqn, train_dir: DIR}`:
  the switcher acts with NoisyNet exploration, turns each episode into transitions at
  its decision boundaries with rewards from the EPISODE outcome, trains (PER, double Q,
  dueling, target sync) and checkpoints DIR/checkpoint/ every 10 episodes and at the
  end. Training seeds start at --seed-base (default 0; evaluation uses 100000+).
  --config: JSON {"dqn": {...DqnConfig; "n_step": 1 (0: Monte-Carlo returns)}, "reward": {"outcome_reward", "slow_call_cost",
  "idle_tick_cost", "tick_cost", "target_slow_share", "cost_step", "share_smoothing", "max_cost"},
  "checkpoint_every": N}. With target_slow_share in [0, 1] the slow call's cost is a
  price that dual ascent moves after every episode (cost += cost_step (episode's slow
  share of ticks - target), starting at slow_call_cost) until System 2 runs that share
  of the ticks; the curve logs the share and the price per episode. Episodes are rounded up to whole trials of every task.
  Episodes go trial by trial through the tasks (order=trials), so no task drifts out of
  the replay. --set (repeatable) passes an override to every launch, e.g.
  log.cameras=false. The state is normalised for the experiment's robot (a config's
  "robot" must be that one; a train_config.json without it means panda), and a two-arm
  experiment's state gets the group arm1 (both arms' features,
  learning/rl/switcher_state.h).
Both write DIR/manifest.json + weights.json (a model folder for `switcher: {kind:
dqn|iql, model: DIR}`), provenance.json, and a learning curve (iql: DIR/training.csv;
dqn: DIR/learning_curve.csv). --resume continues from the checkpoint in DIR; without
it an existing checkpoint is an error.
)";

using Clock = std::chrono::steady_clock;

nlohmann::json ReadConfigFile(const ems::procs::Flags& flags) {
  if (!flags.Has("config")) return nlohmann::json::object();
  try {
    return ems::learning::rl::ReadJsonFile(flags.Get("config", ""));
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument(std::string("--config: ") + error.what());
  }
}

int TrainIql(const ems::procs::Flags& flags, const std::string& out, const std::string& command) {
  using namespace ems::learning::rl;
  if (!flags.Has("data")) throw std::invalid_argument("--algo iql needs --data FILE.h5");
  IqlTraining training;
  training.data_path = flags.Get("data", "");
  training.out_dir = out;
  training.command = command;
  nlohmann::json config_json = ReadConfigFile(flags);
  if (flags.Has("seed")) config_json["seed"] = flags.GetInt64("seed", 1);
  training.config = IqlConfigFromJson(config_json);
  training.steps = flags.GetInt64("steps", 20000);
  training.checkpoint_every = flags.GetInt64("checkpoint-every", 2000);
  training.resume = flags.GetBool("resume", false);
  TrainIqlOffline(training);
  return 0;
}

// Rows of DIR/learning_curve.csv after the header. The switcher appends to the file
// while this polls it, so only rows that end in a newline and have every column of the
// header count; a row still being written is read on the next poll.
std::vector<std::vector<std::string>> CurveRows(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line) || in.eof()) return rows;  // no complete header yet
  const size_t columns = std::count(line.begin(), line.end(), ',') + 1;
  // getline sets eof when the line had no newline: a row still being written.
  while (std::getline(in, line) && !in.eof()) {
    std::vector<std::string> fields;
    std::stringstream stream(line);
    std::string field;
    while (std::getline(stream, field, ',')) fields.push_back(field);
    if (fields.size() == columns && columns >= 10) rows.push_back(fields);
  }
  return rows;
}

// Success rate and slow-decision fraction over the last `window` curve rows.
std::pair<double, double> RecentPerformance(const std::vector<std::vector<std::string>>& rows, size_t window) {
  const size_t first = rows.size() > window ? rows.size() - window : 0;
  double success = 0, decisions = 0, slow = 0;
  for (size_t i = first; i < rows.size(); ++i) {
    success += std::stod(rows[i][2]);
    decisions += std::stod(rows[i][6]);
    slow += std::stod(rows[i][7]);
  }
  const double n = static_cast<double>(rows.size() - first);
  return {n > 0 ? success / n : 0.0, decisions > 0 ? slow / decisions : 0.0};
}

// An online DQN training: where it is, how far it got, and what every launch runs.
struct DqnRun {
  std::string experiment_path, out_dir, bin_dir;
  int episodes = 0;      // to train in all
  int done = 0;          // trained before this run (the checkpoint's)
  size_t num_tasks = 0;  // episodes per trial
  // The overrides of every launch, in the order they apply: every task in turn while
  // learning (a --set may change that), the user's --set, then the learning switcher
  // (which replaces any switcher model the experiment names).
  std::vector<std::string> overrides;
};

// The tasks an experiment resolved by the launcher runs: its list, or every task of its suite.
std::vector<const ems::sim::TaskSpec*> TasksOf(const YAML::Node& resolved) {
  const auto names = resolved["tasks"].as<std::vector<std::string>>();
  if (names.empty()) return ems::sim::TasksInSuite(resolved["suite"].as<std::string>());
  std::vector<const ems::sim::TaskSpec*> tasks;
  for (const std::string& name : names) tasks.push_back(&ems::sim::FindTask(name));
  return tasks;
}

DqnRun PrepareDqnRun(const ems::procs::Flags& flags, const std::string& out) {
  using namespace ems::learning::rl;
  const std::vector<std::string> positional = flags.positional();
  if (positional.size() != 1) throw std::invalid_argument("--algo dqn needs one EXPERIMENT.yaml");
  DqnRun run;
  run.experiment_path = positional[0];
  run.episodes = flags.GetInt("episodes", 0);
  if (run.episodes < 1) throw std::invalid_argument("--algo dqn needs --episodes N (N >= 1)");
  run.out_dir = std::filesystem::absolute(out).string();
  std::filesystem::create_directories(run.out_dir);
  const bool has_checkpoint = std::filesystem::exists(run.out_dir + "/checkpoint/trainer.json");
  if (has_checkpoint && !flags.GetBool("resume", false)) {
    throw std::invalid_argument(run.out_dir + " already holds a checkpoint: pass --resume or choose another --out");
  }
  run.done = has_checkpoint ? ReadJsonFile(run.out_dir + "/checkpoint/trainer.json").at("episodes").get<int>() : 0;
  run.bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path().string();
  const char* root_env = std::getenv("EMS_ROOT");
  const std::string root = root_env ? root_env : std::filesystem::current_path().string();
  run.overrides = {"order=trials"};
  for (const std::string& set : flags.GetAll("set")) run.overrides.push_back(set);
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";  // resolution only: nothing is sent
  if (!has_checkpoint || !std::filesystem::exists(run.out_dir + "/train_config.json")) {
    nlohmann::json config = ReadConfigFile(flags);
    // The experiment's robot and arms set the state, unless the config names them.
    std::vector<std::string> plain = run.overrides;
    plain.insert(plain.end(), {"switcher.kind=always-fast", "switcher.train_dir=\"\"", "switcher.model=\"\""});
    const YAML::Node resolved =
        ems::launcher::LoadExperiment(run.experiment_path, plain, run.bin_dir, run.out_dir, url, root).resolved;
    if (!config.contains("robot")) config["robot"] = resolved["robot"].as<std::string>();
    const int num_arms = TasksOf(resolved).front()->num_arms;  // the launcher checked that every task has them
    if (config.contains("state_features") && !config["state_features"].is_array()) {
      throw std::invalid_argument("--config: state_features must be a list of group names");
    }
    auto features = config.value("state_features", std::vector<std::string>());
    if (num_arms == 2 && std::find(features.begin(), features.end(), "arm1") == features.end()) {
      features.insert(features.begin(), "arm1");
      config["state_features"] = features;
    }
    const OnlineDqnSettings settings = OnlineDqnSettingsFromJson(config);
    WriteJsonFile(run.out_dir + "/train_config.json", ToJson(settings));
  } else if (flags.Has("config")) {
    std::printf("--resume: keeping %s/train_config.json (--config ignored)\n", run.out_dir.c_str());
  }
  run.overrides.insert(run.overrides.end(),
                       {"switcher.kind=dqn", "switcher.train_dir=" + run.out_dir, "switcher.model=\"\""});
  // How many tasks one trial covers: from the experiment as the launcher resolves it.
  const ems::launcher::Experiment experiment =
      ems::launcher::LoadExperiment(run.experiment_path, run.overrides, run.bin_dir, run.out_dir, url, root);
  run.num_tasks = TasksOf(experiment.resolved).size();
  return run;
}

// One launch of the remaining episodes (whole trials of every task), its learning curve
// printed as it grows. The launcher's exit code.
int LaunchRemaining(const DqnRun& run, long long seed_base_flag) {
  const int remaining = run.episodes - run.done;
  const int num_tasks = static_cast<int>(run.num_tasks);
  const int trials = (remaining + num_tasks - 1) / num_tasks;
  const long long seed_base = seed_base_flag + (run.done + num_tasks - 1) / num_tasks;
  const std::string run_dir = run.out_dir + "/runs/from_episode_" + std::to_string(run.done);
  std::filesystem::create_directories(run_dir);
  std::vector<std::string> argv = {run.bin_dir + "/ems_launch", run.experiment_path};
  for (const std::string& set : run.overrides) argv.insert(argv.end(), {"--set", set});
  argv.insert(argv.end(), {"--set", "trials=" + std::to_string(trials), "--set",
                           "seed_base=" + std::to_string(seed_base), "--out", run_dir, "--quiet"});
  std::printf("training %d episodes (%d trials x %d tasks, seeds from %lld) in %s\n", trials * num_tasks, trials,
              num_tasks, seed_base, run_dir.c_str());
  const auto started = Clock::now();
  const pid_t pid = ems::launcher::SpawnCommand(argv, run_dir + "/launch.out");
  int status = 0;
  size_t printed = 0;
  while (true) {
    const pid_t result = waitpid(pid, &status, WNOHANG);
    const auto rows = CurveRows(run.out_dir + "/learning_curve.csv");
    if (rows.size() != printed) {
      printed = rows.size();
      const auto [success, slow] = RecentPerformance(rows, 20);
      std::printf("\repisode %s/%d  last-20 success %.0f %%  slow decisions %.0f %%  updates %s  %.0f s",
                  rows.back()[0].c_str(), run.done + trials * num_tasks, 100 * success, 100 * slow,
                  rows.back()[9].c_str(), std::chrono::duration<double>(Clock::now() - started).count());
      std::fflush(stdout);
    }
    if (result == pid) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  std::printf("\n");
  const int exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (exit_code != 0) {
    std::fprintf(stderr,
                 "ems train switcher: the process set exited with %d; see %s/launch.out (resume with --resume)\n",
                 exit_code, run_dir.c_str());
  }
  return exit_code;
}

void WriteDqnProvenance(const ems::procs::Flags& flags, const DqnRun& run, const std::string& command) {
  using namespace ems::learning::rl;
  const auto [success, slow] = RecentPerformance(CurveRows(run.out_dir + "/learning_curve.csv"), 50);
  const nlohmann::json trainer = ReadJsonFile(run.out_dir + "/checkpoint/trainer.json");
  const nlohmann::json settings = ReadJsonFile(run.out_dir + "/train_config.json");
  ems::learning::Provenance provenance;
  provenance.command = command;
  if (flags.GetBool("resume", false)) provenance.commands = ems::learning::CommandsSoFar(run.out_dir, command);
  provenance.revision = ems::learning::SourceRevision();
  provenance.trainer = {{"kind", "dqn"}, {"config", settings}};
  // Online: it learnt from the episodes of this experiment on training seeds.
  provenance.data = ems::learning::FileProvenance(std::filesystem::absolute(run.experiment_path).string());
  provenance.data["training_seed_base"] = flags.GetInt64("seed-base", 0);
  provenance.data["overrides"] = flags.GetAll("set");
  provenance.seed = settings["dqn"]["seed"].get<unsigned long long>();
  provenance.wall_s = trainer.value("wall_s", 0.0);
  provenance.metrics = {{"episodes", trainer["episodes"]},
                        {"updates", trainer["updates"]},
                        {"replay", trainer["replay"]},
                        {"last_50_success_rate", success},
                        {"last_50_slow_decision_fraction", slow}};
  ems::learning::WriteProvenance(run.out_dir, provenance);
  std::printf(
      "wrote %s (manifest.json, weights.json, provenance.json, learning_curve.csv): %d episodes, last-50 "
      "success %.0f %%, slow decisions %.0f %%\n",
      run.out_dir.c_str(), trainer["episodes"].get<int>(), 100 * success, 100 * slow);
}

int TrainDqn(const ems::procs::Flags& flags, const std::string& out, const std::string& command) {
  const DqnRun run = PrepareDqnRun(flags, out);
  int exit_code = 0;
  if (run.episodes <= run.done) {
    std::printf("%s: %d of %d episodes already trained\n", run.out_dir.c_str(), run.done, run.episodes);
  } else {
    exit_code = LaunchRemaining(run, flags.GetInt64("seed-base", 0));
  }
  if (!std::filesystem::exists(run.out_dir + "/manifest.json")) {
    throw std::runtime_error("no model was exported to " + run.out_dir +
                             " (see the switcher's stderr in the run folder)");
  }
  WriteDqnProvenance(flags, run, command);
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  return ems::procs::RunTool("ems train switcher", [&] {
    ems::procs::Flags flags(
        argc, argv, kUsage,
        {"algo", "data", "out", "steps", "config", "checkpoint-every", "seed", "episodes", "seed-base", "set"},
        {"resume"});
    std::vector<std::string> positional = flags.positional();
    const std::string algo = flags.GetChoice("algo", "", {"iql", "dqn"});
    if (!flags.Has("out")) throw std::invalid_argument("--out DIR is required (see --help)");
    const std::string command = ems::learning::CommandLine(argc, argv);
    if (algo == "iql") {
      if (!positional.empty() && !(positional.size() == 1 && positional[0] == "switcher")) {
        throw std::invalid_argument("--algo iql takes no positional arguments");
      }
      return TrainIql(flags, flags.Get("out", ""), command);
    }
    return TrainDqn(flags, flags.Get("out", ""), command);
  });
}
