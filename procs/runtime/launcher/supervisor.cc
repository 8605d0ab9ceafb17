#include "procs/runtime/launcher/supervisor.h"

#include <cstdlib>
#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <deque>
#include <fstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "procs/runtime/launcher/shell.h"
#include "procs/runtime/node/lcm_node.h"

namespace ems::launcher {

namespace {
const std::pair<const char*, const char*> kRigEnvironment[] = {{"OPENBLAS_NUM_THREADS", "1"},
                                                               {"MALLOC_MMAP_THRESHOLD_", "33554432"},
                                                               {"MALLOC_TRIM_THRESHOLD_", "4294967296"},
                                                               {"MALLOC_TOP_PAD_", "268435456"}};
// A remote process's stop: SIGINT, then SIGKILL after this (SshArgv).
constexpr double kRemoteGraceS = 3.0;
}  // namespace

std::vector<const char*> RigEnvironmentNames() {
  std::vector<const char*> names;
  for (const auto& [name, value] : kRigEnvironment) names.push_back(name);
  return names;
}

bool SetRigEnvironment() {
  bool changed = false;
  for (const auto& [name, value] : kRigEnvironment) {
    if (std::getenv(name) == nullptr) {
      setenv(name, value, 0);
      changed = true;
    }
  }
  return changed;
}

double MonotonicNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

pid_t SpawnCommand(const std::vector<std::string>& args, const std::string& output_path) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed for " + args.at(0));
  if (pid == 0) {
    if (!output_path.empty()) {
      const int out = open(output_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (out >= 0) {
        dup2(out, STDOUT_FILENO);
        dup2(out, STDERR_FILENO);
      }
    }
    std::vector<char*> argv;
    for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

namespace {
// A wait status as an exit code: the code, or 128 + the signal.
int ExitCode(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }
}  // namespace

int WaitForExit(pid_t pid) {
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return ExitCode(status);
}

Supervisor::Supervisor(std::string run_dir) : run_dir_(std::move(run_dir)), started_s_(MonotonicNowS()) {
  int lifeline[2];
  if (pipe2(lifeline, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
  ssh_stdin_ = lifeline[0];
  ssh_lifeline_ = lifeline[1];
}

std::string LogPartPath(const std::string& path, int part) {
  const std::string suffix = ".lcm";
  const std::string stem =
      path.size() > suffix.size() && path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0
          ? path.substr(0, path.size() - suffix.size())
          : path;
  return stem + ".part" + std::to_string(part) + suffix;
}

void Supervisor::Event(const std::string& text) {
  char stamp[32];
  std::snprintf(stamp, sizeof(stamp), "%.3f s ", MonotonicNowS() - started_s_);
  events_.push_back(stamp + text);
}

Supervisor::~Supervisor() {
  for (auto& [name, child] : children_) {
    if (child.running) kill(-child.pid, SIGKILL);
    if (child.standby_pid > 0) kill(-child.standby_pid, SIGKILL);
  }
  close(ssh_stdin_);
  close(ssh_lifeline_);
}

void Supervisor::Start(const ProcessSpec& spec) {
  Child& child = children_[spec.name];
  child.spec = spec;
  child.backoff_s = spec.restart.backoff_initial_s;
  Spawn(child);
}

pid_t Supervisor::Fork(const Child& child, bool standby, int incarnation) {
  const std::string out_path = run_dir_ + "/" + child.spec.name + ".stdout";
  const std::string err_path = run_dir_ + "/" + child.spec.name + ".stderr";
  // A pipe closed on exec tells the parent whether exec succeeded.
  int status_pipe[2];
  if (pipe2(status_pipe, O_CLOEXEC) != 0) throw std::runtime_error("pipe2 failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed for " + child.spec.name);
  if (pid == 0) {
    setpgid(0, 0);
    const int out = open(out_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    const int err = open(err_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (out >= 0) dup2(out, STDOUT_FILENO);
    if (err >= 0) dup2(err, STDERR_FILENO);
    if (!child.spec.ssh_target.empty()) {
      dup2(ssh_stdin_, STDIN_FILENO);  // the lifeline: see SshArgv
    } else {
      const int null = open("/dev/null", O_RDONLY);
      if (null >= 0) dup2(null, STDIN_FILENO);
    }
    // 0 for the first start, k after the k-th respawn: a restarted process can tell its
    // messages apart from its earlier incarnation's (the fuser's decision ids do).
    setenv("EMS_INCARNATION", std::to_string(incarnation).c_str(), 1);
    if (!child.spec.netns.empty()) {
      // Another host: the process joins that network namespace before it execs.
      const int ns = open(("/var/run/netns/" + child.spec.netns).c_str(), O_RDONLY | O_CLOEXEC);
      if (ns < 0 || setns(ns, CLONE_NEWNET) != 0) {
        const int error = errno;
        (void)!write(status_pipe[1], &error, sizeof(error));
        _exit(127);
      }
      close(ns);
    }
    if (standby) {
      // Blocked from exec on, so a promotion (or a stop) that comes while the standby is
      // still loading waits for AwaitPromotionIfStandby instead of killing it.
      setenv("EMS_STANDBY", "1", 1);
      procs::BlockStandbySignals();
    } else {
      unsetenv("EMS_STANDBY");
    }
    // A logger starved of CPU drops datagrams (its LCM queue overflows while the rig's
    // processes run): it gets a higher priority than the rig where that is allowed
    // (root, CAP_SYS_NICE); elsewhere it stays at the launcher's.
    if (child.spec.priority_boost != 0) {
      (void)setpriority(PRIO_PROCESS, 0, getpriority(PRIO_PROCESS, 0) - child.spec.priority_boost);
    }
    // SCHED_BATCH (log.scheduling): the child's wake-ups do not preempt the running
    // process, so a logger drains its socket in batches instead of waking per datagram.
    if (child.spec.batch_scheduling) {
      const sched_param param{};
      (void)sched_setscheduler(0, SCHED_BATCH, &param);
    }
    std::vector<std::string> args = child.spec.argv;
    if (child.spec.is_logger && incarnation > 0) args.back() = LogPartPath(args.back(), incarnation);
    if (!child.spec.ssh_target.empty()) {
      // Another machine: the environment a local child inherits goes on the command line.
      std::vector<std::string> environment = {"EMS_INCARNATION=" + std::to_string(incarnation)};
      for (const char* name : RigEnvironmentNames()) {
        if (const char* value = std::getenv(name)) environment.push_back(std::string(name) + "=" + value);
      }
      char cwd[4096];
      const std::string directory = getcwd(cwd, sizeof(cwd)) != nullptr ? cwd : "";
      args = SshArgv(child.spec.ssh_target, child.spec.ssh_options, environment, directory, args, kRemoteGraceS);
    }
    std::vector<char*> argv;
    for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
    argv.push_back(nullptr);
    execvp(argv[0], argv.data());
    const int error = errno;
    (void)!write(status_pipe[1], &error, sizeof(error));
    _exit(127);
  }
  setpgid(pid, pid);
  close(status_pipe[1]);
  int exec_error = 0;
  const ssize_t got = read(status_pipe[0], &exec_error, sizeof(exec_error));
  close(status_pipe[0]);
  if (got == sizeof(exec_error)) {
    waitpid(pid, nullptr, 0);
    throw std::runtime_error("cannot start " + child.spec.name + " (" + child.spec.argv[0] +
                             "): " + std::strerror(exec_error));
  }
  return pid;
}

void Supervisor::Spawn(Child& child) {
  if (child.standby_pid > 0) {
    // A standby that died since the last Poll is reaped here and replaced by a cold start.
    int status = 0;
    struct rusage usage {};
    if (wait4(child.standby_pid, &status, WNOHANG, &usage) == child.standby_pid) StandbyExited(child, status, usage);
  }
  if (child.standby_pid > 0) {
    // The standby has LibTorch and its model loaded: it joins the rig at once.
    child.pid = child.standby_pid;
    child.standby_pid = -1;
    kill(child.pid, SIGUSR1);
    ++child.promotions;
    Event(child.spec.name + ": standby promoted, pid " + std::to_string(child.pid));
  } else {
    child.pid = Fork(child, false, child.starts);
    if (child.starts > 0) Event(child.spec.name + ": respawned, pid " + std::to_string(child.pid));
  }
  child.running = true;
  child.next_start_s = 0.0;
  ++child.starts;
  if (child.spec.standby && child.spec.restart.when != "never" && !stopping_ &&
      child.starts <= child.spec.restart.max_restarts) {
    SpawnStandby(child);
  }
}

void Supervisor::SpawnStandby(Child& child) {
  // The incarnation it will have once promoted.
  child.standby_pid = Fork(child, true, child.starts);
  ++child.standbys;
}

void Supervisor::StandbyExited(Child& child, int status, const struct rusage& usage) {
  Account(child, usage);
  child.standby_pid = -1;
  if (!stopping_) Event(child.spec.name + ": standby exited " + std::to_string(ExitCode(status)) + ", not replaced");
}

void Supervisor::Account(Child& child, const struct rusage& usage) {
  child.cpu_user_s += usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6;
  child.cpu_system_s += usage.ru_stime.tv_sec + usage.ru_stime.tv_usec * 1e-6;
  child.voluntary_switches += usage.ru_nvcsw;
  child.involuntary_switches += usage.ru_nivcsw;
  child.max_rss_kb = std::max(child.max_rss_kb, static_cast<long>(usage.ru_maxrss));
}

std::vector<std::string> Supervisor::Poll() {
  std::vector<std::string> exited;
  int status = 0;
  pid_t pid;
  struct rusage usage {};
  while ((pid = wait4(-1, &status, WNOHANG, &usage)) > 0) {
    for (auto& [name, child] : children_) {
      if (child.standby_pid == pid) {
        StandbyExited(child, status, usage);
        continue;
      }
      if (child.pid != pid || !child.running) continue;
      child.running = false;
      Account(child, usage);
      child.last_exit_code = ExitCode(status);
      exited.push_back(name);
      const RestartPolicy& policy = child.spec.restart;
      const bool failed = child.last_exit_code != 0;
      // A runner that finished (exit 0) ends the run; a crashed one resumes from its progress file.
      const bool respawn = !stopping_ && child.starts <= policy.max_restarts &&
                           (policy.when == "always" || (policy.when == "on-failure" && failed));
      std::string event = name + ": exit " + std::to_string(child.last_exit_code);
      if (WIFSIGNALED(status)) event += " (signal " + std::to_string(WTERMSIG(status)) + ")";
      if (respawn) {
        child.next_start_s = MonotonicNowS() + child.backoff_s;
        event += ", respawn in " + std::to_string(child.backoff_s) + " s";
        child.backoff_s = std::min(2 * child.backoff_s, policy.backoff_max_s);
      }
      Event(event);
    }
  }
  const double now = MonotonicNowS();
  for (auto& [name, child] : children_) {
    if (!child.running && child.next_start_s > 0 && now >= child.next_start_s) Spawn(child);
  }
  return exited;
}

void Supervisor::StopGroup(bool loggers, double grace_s) {
  for (auto& [name, child] : children_) {
    child.next_start_s = 0.0;  // no respawns while stopping
    if (child.spec.is_logger != loggers) continue;
    if (child.running) kill(-child.pid, SIGINT);
    if (child.standby_pid > 0) kill(-child.standby_pid, SIGKILL);  // it has nothing to flush
  }
  const double deadline = MonotonicNowS() + grace_s;
  auto any_running = [&] {
    for (auto& [name, child] : children_) {
      if ((child.running || child.standby_pid > 0) && child.spec.is_logger == loggers) return true;
    }
    return false;
  };
  while (any_running() && MonotonicNowS() < deadline) {
    Poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (auto& [name, child] : children_) {
    if (child.spec.is_logger != loggers) continue;
    if (child.running) {
      kill(-child.pid, SIGKILL);
      Event(name + ": did not stop within " + std::to_string(grace_s) + " s, killed");
    }
  }
  while (any_running()) {
    Poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void Supervisor::StopAll(double grace_s) {
  stopping_ = true;
  StopGroup(false, grace_s);
  // Let the logger write the last messages before it goes.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  StopGroup(true, grace_s);
}

std::string Supervisor::ResourcesJson() const {
  nlohmann::json all = nlohmann::json::object();
  for (const auto& [name, c] : children_) {
    all[name] = {{"starts", c.starts},
                 {"exit_code", c.last_exit_code},
                 {"cpu_user_s", c.cpu_user_s},
                 {"cpu_system_s", c.cpu_system_s},
                 {"voluntary_switches", c.voluntary_switches},
                 {"involuntary_switches", c.involuntary_switches},
                 {"max_rss_kb", c.max_rss_kb},
                 {"standbys", c.standbys},
                 {"promotions", c.promotions}};
  }
  return all.dump(2) + "\n";
}

std::string Supervisor::StderrTail(const std::string& name, int lines) const {
  return FileTail(run_dir_ + "/" + name + ".stderr", lines);
}

std::string FileTail(const std::string& path, int lines) {
  std::ifstream in(path);
  std::deque<std::string> tail;
  std::string line;
  while (std::getline(in, line)) {
    tail.push_back(line);
    if (static_cast<int>(tail.size()) > lines) tail.pop_front();
  }
  std::string out;
  for (const std::string& l : tail) out += "    " + l + "\n";
  return out;
}

std::string CommandOutput(const std::string& command, int* status) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) {
    if (status != nullptr) *status = 128;
    return out;
  }
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
  const int raw = pclose(pipe);
  if (status != nullptr) *status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128;
  return out;
}

}  // namespace ems::launcher
