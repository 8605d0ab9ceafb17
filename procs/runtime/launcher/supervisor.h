#pragma once

#include <sys/resource.h>
#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

#include "procs/runtime/launcher/experiment.h"

namespace ems::launcher {

// Starts, watches, respawns and stops the processes of one set. Each child runs in
// its own process group (the launcher alone decides the stop order), with stdout and
// stderr appended to <run_dir>/<name>.stdout / .stderr across restarts. A child with
// ProcessSpec::standby has a second, loaded instance waiting; its respawn promotes that
// one (SIGUSR1) and starts the next standby behind it. A standby that dies is not
// replaced until the next promotion would need it (the respawn is then a cold start).
// Loggers run at the launcher's nice value minus this (a higher priority than the
// rig's processes, which keep the launcher's), when the system allows it.
constexpr int kLoggerPriorityBoost = 5;  // the default of ProcessSpec::priority_boost for loggers

class Supervisor {
 public:
  struct Child {
    ProcessSpec spec;
    pid_t pid = -1;
    bool running = false;
    int starts = 0;
    int last_exit_code = 0;     // exit status, or 128 + signal
    double next_start_s = 0.0;  // pending respawn time (monotonic), 0 if none
    double backoff_s = 0.0;
    pid_t standby_pid = -1;  // the loaded standby waiting to take over (spec.standby), or -1
    int standbys = 0;        // standbys started
    int promotions = 0;      // respawns served by promoting the standby
    // Resources used, summed over every incarnation that has exited (getrusage of the
    // reaped child: its own threads, not the children it may spawn itself).
    double cpu_user_s = 0.0;
    double cpu_system_s = 0.0;
    long voluntary_switches = 0;    // waits: blocked on a socket, a sleep
    long involuntary_switches = 0;  // preemptions: more runnable threads than cores
    long max_rss_kb = 0;
  };

  explicit Supervisor(std::string run_dir);
  ~Supervisor();
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  // Throws std::runtime_error if the executable cannot be started.
  void Start(const ProcessSpec& spec);
  // Reaps exited children and respawns them per their restart policy. Returns the
  // names of children that exited since the last call.
  std::vector<std::string> Poll();
  // SIGINT to every non-logger child, SIGKILL after `grace_s`; then the logger alike.
  void StopAll(double grace_s);

  const Child& child(const std::string& name) const { return children_.at(name); }
  bool Has(const std::string& name) const { return children_.count(name) > 0; }
  // The last lines of a child's stderr (for error reports).
  std::string StderrTail(const std::string& name, int lines = 20) const;
  // Human-readable restart log, each line stamped with the seconds since the supervisor
  // started ("12.345 s slow_policy: exit 137 (signal 9), respawn in 0.01 s", then
  // "12.356 s slow_policy: respawned, pid 4242").
  const std::vector<std::string>& events() const { return events_; }
  // Every child's starts, last exit code and resources as JSON, for <run_dir>/processes.json
  // (complete once every child has exited, i.e. after StopAll).
  std::string ResourcesJson() const;

 private:
  void Spawn(Child& child);
  // Forks and execs the child's command in a process group of its own; a standby gets
  // EMS_STANDBY=1 and starts with its promotion and stop signals blocked.
  pid_t Fork(const Child& child, bool standby, int incarnation);
  void SpawnStandby(Child& child);
  void Account(Child& child, const struct rusage& usage);
  // A reaped standby: its resources counted, no standby left (the next respawn is cold).
  void StandbyExited(Child& child, int status, const struct rusage& usage);
  void StopGroup(bool loggers, double grace_s);

  void Event(const std::string& text);

  std::string run_dir_;
  double started_s_ = 0.0;
  // The standard input of every child on an ssh host: the read end of a pipe whose write
  // end only the supervisor holds, so that the remote process ends with it (SshArgv).
  int ssh_stdin_ = -1, ssh_lifeline_ = -1;
  std::map<std::string, Child> children_;
  std::vector<std::string> events_;
  bool stopping_ = false;
};

double MonotonicNowS();

// Sets, where unset, the environment every rig process runs with (children inherit it):
// one OpenBLAS thread (its threads inside LibTorch's own oversubscribe the cores, and a
// different count sums in another order: ems serve's actions then differ from the
// in-process policy's in the 7th digit), and glibc heap settings that keep freed memory
// (by default every freed camera frame and tensor goes back to the kernel and is
// faulted in again at the next tick). Returns true when it changed anything.
bool SetRigEnvironment();
// The names of those settings (a process on an ssh host gets them on its command line).
std::vector<const char*> RigEnvironmentNames();

// The file a logger's k-th respawn writes: "run/log.lcm" -> "run/log.part<k>.lcm",
// "run/log.CAMERAS.lcm" -> "run/log.CAMERAS.part<k>.lcm" (k >= 1). LcmLogReader reads a
// run's log.lcm merged with every log.*.lcm beside it, so the parts read as one log.
std::string LogPartPath(const std::string& path, int part);

// The standard output of a shell command (popen), and its exit status in *status when
// given (128 when it did not exit normally).
std::string CommandOutput(const std::string& command, int* status = nullptr);
// The last `lines` lines of a text file, each indented by four spaces (for error reports).
std::string FileTail(const std::string& path, int lines);

// Starts `argv` (argv[0] a path) as a child with stdout and stderr to `output_path`
// (appended; inherited when empty); returns its pid.
pid_t SpawnCommand(const std::vector<std::string>& argv, const std::string& output_path = "");
// Waits for a child; its exit code, or 128 + signal.
int WaitForExit(pid_t pid);

}  // namespace ems::launcher
