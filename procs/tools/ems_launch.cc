// ems launch: starts the process set an experiment file describes, records the run
// (log, resolved config, git revision and diff, each process's output, results) and
// stops everything when the runner finishes or on Ctrl-C.
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "analysis/success_rate.h"
#include "lcmtypes/buses.h"
#include "procs/runtime/launcher/experiment.h"
#include "procs/runtime/launcher/supervisor.h"

namespace {

constexpr const char* kUsage = R"(usage: ems launch EXPERIMENT.yaml [--set key=value ...] [--out DIR] [--quiet]

Starts the experiment's process set on its own LCM URL (a free port, ttl=0), the
stock lcm-logger on every channel, and the runner; waits for the runner to finish,
then stops every process (SIGINT, grace period, SIGKILL). Crashed processes are
respawned with back-off (10 ms doubling to 1 s). A process that exits with a usage
or configuration error (exit code 2) stops the run with its own message.
  --set key=value  override a field of the file (dots for nesting: switcher.kind=every-k)
  --out DIR        run folder (default runs/<experiment>-<date>-<time>)
  --dry-run        resolve and check the experiment, write config.yaml, config/*.json and commands.txt
                   (what would run), start nothing
Run folder: log.lcm, config.yaml (as resolved), config/<process>.json (each process's section,
its --config), git.txt (revision, status), git.diff,
<process>.stdout/.stderr, events.txt (restarts), results.json.
)";

volatile std::sig_atomic_t interrupted = 0;
void OnSignal(int) { interrupted = 1; }

std::string Timestamp() {
  const std::time_t now = std::time(nullptr);
  char text[32];
  std::strftime(text, sizeof(text), "%Y%m%d-%H%M%S", std::localtime(&now));
  return text;
}

void PrintResults(const std::string& path) {
  std::ifstream in(path);
  if (!in) return;
  const nlohmann::json results = nlohmann::json::parse(in);
  std::map<std::string, std::pair<int, int>> per_task;
  double steps = 0;
  for (const auto& e : results["episodes"]) {
    auto& [successes, trials] = per_task[e["task"].get<std::string>()];
    successes += e["success"].get<bool>();
    ++trials;
    steps += e["steps"].get<int>();
  }
  std::printf("\n%-34s %9s\n", "task", "success");
  int total_successes = 0, total = 0;
  for (const auto& [task, counts] : per_task) {
    std::printf("%-34s %4d/%-4d\n", task.c_str(), counts.first, counts.second);
    total_successes += counts.first;
    total += counts.second;
  }
  const auto& s = results["summary"];
  const ems::analysis::Interval interval = ems::analysis::WilsonInterval(total_successes, total);
  std::printf("\n| system | S.R. | 95%% Wilson | rho_sw | f_action (Hz) | completion (s) | mean steps |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  std::printf("| %s | %.1f %% | [%.1f, %.1f] | %s | %.1f | %.2f | %.1f |\n",
              results["system"].get<std::string>().c_str(), 100 * s["success_rate"].get<double>(), 100 * interval.low,
              100 * interval.high,
              s["rho_sw"].is_null() ? "inf" : std::to_string(s["rho_sw"].get<double>()).substr(0, 5).c_str(),
              s["f_action_hz"].get<double>(), s["mean_completion_s"].get<double>(), total ? steps / total : 0.0);
}

struct LaunchArgs {
  std::string experiment_path, out_dir;
  std::vector<std::string> overrides;
  bool quiet = false, dry_run = false;
};

// The command line; nullopt with *exit_code set when the run ends here (--help, a usage error).
std::optional<LaunchArgs> ParseArgs(int argc, char** argv, int* exit_code) {
  LaunchArgs args;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(kUsage, stdout);
      *exit_code = 0;
      return std::nullopt;
    } else if (arg == "--set" && i + 1 < argc) {
      args.overrides.push_back(argv[++i]);
    } else if (arg.rfind("--set=", 0) == 0) {
      args.overrides.push_back(arg.substr(6));
    } else if (arg == "--out" && i + 1 < argc) {
      args.out_dir = argv[++i];
    } else if (arg == "--quiet") {
      args.quiet = true;
    } else if (arg == "--dry-run") {
      args.dry_run = true;
    } else if (arg.rfind("--", 0) == 0 || !args.experiment_path.empty()) {
      std::fprintf(stderr, "ems launch: unexpected argument '%s' (see --help)\n", arg.c_str());
      *exit_code = 2;
      return std::nullopt;
    } else {
      args.experiment_path = arg;
    }
  }
  if (args.experiment_path.empty()) {
    std::fputs(kUsage, stderr);
    *exit_code = 2;
    return std::nullopt;
  }
  return args;
}

// The run folder (made) and the experiment resolved into it. Throws on a bad experiment.
ems::launcher::Experiment ResolveExperiment(const LaunchArgs& args, const std::filesystem::path& root,
                                            std::filesystem::path* run_dir) {
  using namespace ems::launcher;
  const std::filesystem::path bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path();
  const YAML::Node name_probe = YAML::LoadFile(args.experiment_path);
  const std::string name = name_probe["experiment"] ? name_probe["experiment"].as<std::string>()
                                                    : std::filesystem::path(args.experiment_path).stem().string();
  *run_dir = args.out_dir.empty() ? root / "runs" / (name + "-" + Timestamp() + "-" + std::to_string(getpid()))
                                  : std::filesystem::path(args.out_dir);
  std::filesystem::create_directories(*run_dir);
  *run_dir = std::filesystem::canonical(*run_dir);
  return LoadExperiment(args.experiment_path, args.overrides, bin_dir.string(), run_dir->string(),
                        LocalLcmUrl(PickFreeUdpPort()), root.string());
}

// config.yaml, each process's config/<name>.json, git.txt, git.diff and commands.txt;
// the loggers' folders.
void RecordRun(const ems::launcher::Experiment& experiment, const std::filesystem::path& run_dir,
               const std::filesystem::path& root) {
  using namespace ems::launcher;
  std::ofstream(run_dir / "config.yaml") << experiment.resolved << '\n';
  WriteProcessConfigs(experiment);
  const std::string git = "git -C '" + root.string() + "' ";
  std::ofstream(run_dir / "git.txt") << "revision: " << CommandOutput(git + "rev-parse HEAD 2>/dev/null") << "status:\n"
                                     << CommandOutput(git + "status --short 2>/dev/null");
  std::ofstream(run_dir / "git.diff") << CommandOutput(git + "diff HEAD 2>/dev/null");
  std::ofstream commands(run_dir / "commands.txt");
  for (const ProcessSpec& spec : experiment.processes) {
    // A logger's file may sit in a folder of its own (the mirror's mirror/log.lcm).
    if (spec.is_logger) std::filesystem::create_directories(std::filesystem::path(spec.argv.back()).parent_path());
    commands << spec.name << (spec.Placement().empty() ? "" : " (" + spec.Placement() + ")") << ":";
    for (const std::string& arg : spec.argv) commands << " " << arg;
    commands << "\n";
  }
}

// Starts every process, loggers first (listening before anything is published).
void StartAll(const ems::launcher::Experiment& experiment, ems::launcher::Supervisor& supervisor) {
  for (size_t i = 0; i < experiment.processes.size(); ++i) {
    const ems::launcher::ProcessSpec& spec = experiment.processes[i];
    supervisor.Start(spec);
    const bool last_logger =
        spec.is_logger && (i + 1 == experiment.processes.size() || !experiment.processes[i + 1].is_logger);
    if (last_logger) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

// Whether a process that exited ends the run: the runner finishing (or failing for
// good), a usage or configuration error (exit 2, or 127: not startable), or a logger
// out of restarts. Sets *exit_code and *failure when it does.
bool EndsTheRun(const ems::launcher::Supervisor& supervisor, const std::string& name, int* exit_code,
                std::string* failure) {
  const auto& child = supervisor.child(name);
  const int code = child.last_exit_code;
  const bool respawning = child.next_start_s > 0;
  if (child.spec.is_runner) {
    if (code != 0 && respawning && code != 2 && code != 127) return false;  // it resumes from runner_progress.jsonl
    if (code != 0) {
      *exit_code = 1;
      *failure = "the runner failed (exit " + std::to_string(code) + "):\n" + supervisor.StderrTail(name);
    }
    return true;
  }
  if (code == 2 || code == 127) {
    // A usage or configuration error: respawning cannot help.
    *exit_code = 2;
    *failure = name + " cannot run (exit " + std::to_string(code) + "):\n" + supervisor.StderrTail(name);
    return true;
  }
  if (child.spec.is_logger && child.next_start_s == 0) {
    // A logger that will not be respawned (its restarts used up): nothing would record the run.
    *exit_code = 1;
    *failure = "lcm-logger stopped (exit " + std::to_string(code) + "):\n" + supervisor.StderrTail(name);
    return true;
  }
  return false;
}

// Runs the set until the runner finishes, a process ends the run, or Ctrl-C; then
// stops every process and writes events.txt and processes.json. The launcher's exit code.
int Supervise(const ems::launcher::Experiment& experiment, const std::filesystem::path& run_dir, bool quiet) {
  ems::launcher::Supervisor supervisor(run_dir.string());
  int exit_code = 0;
  std::string failure;
  try {
    StartAll(experiment, supervisor);
    size_t events_shown = 0;
    bool finished = false;
    while (!interrupted && !finished) {
      const std::vector<std::string> exited = supervisor.Poll();
      for (; events_shown < supervisor.events().size(); ++events_shown) {
        if (!quiet) std::printf("launcher: %s\n", supervisor.events()[events_shown].c_str());
      }
      for (const std::string& name : exited) finished = EndsTheRun(supervisor, name, &exit_code, &failure) || finished;
      if (!finished) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (interrupted) {
      exit_code = 130;
      failure = "interrupted";
    }
  } catch (const std::exception& error) {
    exit_code = 2;
    failure = error.what();
  }
  supervisor.StopAll(experiment.stop_grace_s);
  {
    std::ofstream events(run_dir / "events.txt");
    for (const std::string& event : supervisor.events()) events << event << "\n";
  }
  std::ofstream(run_dir / "processes.json") << supervisor.ResourcesJson();
  if (!failure.empty()) std::fprintf(stderr, "ems launch: %s\n", failure.c_str());
  return exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  int exit_code = 0;
  const std::optional<LaunchArgs> args = ParseArgs(argc, argv, &exit_code);
  if (!args) return exit_code;
  ems::launcher::SetRigEnvironment();  // children inherit it
  const char* root_env = std::getenv("EMS_ROOT");
  const std::filesystem::path root = root_env ? root_env : std::filesystem::current_path();
  ems::launcher::Experiment experiment;
  std::filesystem::path run_dir;
  try {
    experiment = ResolveExperiment(*args, root, &run_dir);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ems launch: %s\n", error.what());
    return 2;
  }
  RecordRun(experiment, run_dir, root);
  if (args->dry_run) {
    std::printf("run folder: %s (dry run: config.yaml, config/*.json and commands.txt written, nothing started)\n",
                run_dir.c_str());
    return 0;
  }
  std::printf("run folder: %s\nLCM URL:    %s   (watch: ./ems spy --lcm-url '%s')\n", run_dir.c_str(),
              experiment.lcm_url.c_str(), experiment.lcm_url.c_str());
  if (!experiment.bus_ports.empty()) {
    std::printf("LCM buses:  %s (ports of the same group; each logged to log.<CHANNEL>.lcm)\n",
                ems::buses::Format(experiment.bus_ports).c_str());
  }
  std::fflush(stdout);

  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  exit_code = Supervise(experiment, run_dir, args->quiet);
  if (exit_code == 0) {
    PrintResults((run_dir / "results.json").string());
    std::printf("\nrun folder: %s\n", run_dir.c_str());
  }
  return exit_code;
}
