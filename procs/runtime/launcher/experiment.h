#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

namespace ems::launcher {

struct RestartPolicy {
  std::string when = "on-failure";  // never | on-failure | always
  double backoff_initial_s = 0.01;  // first respawn delay, doubling per crash
  double backoff_max_s = 1.0;       // delay cap
  int max_restarts = 20;            // then the process stays down
  // A hot standby (policies only): auto (on in the realtime clock, where a respawn's
  // wait is wall time the arm holds; off in lockstep, where the world waits anyway),
  // true or false. See ProcessSpec::standby.
  std::string standby = "auto";

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("when", &when);
    archive->Visit("backoff_initial_s", &backoff_initial_s);
    archive->Visit("backoff_max_s", &backoff_max_s);
    archive->Visit("max_restarts", &max_restarts);
    archive->Visit("standby", &standby);
  }
};

// One process of the set, ready to exec.
struct ProcessSpec {
  std::string name;               // e.g. "slow_policy"
  std::vector<std::string> argv;  // argv[0] is the executable path
  // The process's resolved section (procs/runtime/node/process_config.h), written to
  // config_path before it starts (WriteProcessConfigs) and named by its --config; null
  // for a process configured by flags alone.
  nlohmann::json config;
  std::string config_path;
  RestartPolicy restart;
  bool is_runner = false;  // the set stops when the runner exits
  bool is_logger = false;  // started first, stopped last
  // Nice levels above the launcher's (loggers: log.priority_boost), where the system
  // allows it (root, CAP_SYS_NICE); 0 keeps the launcher's.
  int priority_boost = 0;
  // SCHED_BATCH instead of SCHED_OTHER: its wake-ups do not preempt the running process,
  // so it reads its socket in batches when a core is free, at its fair share of the CPU.
  bool batch_scheduling = false;
  // A second instance starts with the process and waits, loaded but unheard, to take
  // over the moment the active one dies (AwaitPromotionIfStandby); a new standby then
  // starts behind it. Costs a second model in memory; buys a respawn without LibTorch's
  // start-up and the model load (the policies' 1.7 s, issue 17).
  bool standby = false;
  // Runs in this network namespace (/var/run/netns/<netns>: processes.<name>.host's
  // hosts entry); empty: the launcher's own.
  std::string netns;
  // Or on this ssh host (user@address; SshArgv), with these extra ssh options.
  std::string ssh_target;
  std::vector<std::string> ssh_options;
  // Where it runs, for commands.txt and messages: "", "network namespace NS" or "ssh TARGET".
  std::string Placement() const;
};

// An experiment file resolved against defaults, overrides and the run folder.
struct Experiment {
  std::string name;
  std::string clock;  // lockstep | realtime
  std::string lcm_url;
  std::map<std::string, int> bus_ports;  // channels on a port of their own (lcm_buses), by channel
  double stop_grace_s = 3.0;             // SIGINT, then SIGKILL after this
  YAML::Node resolved;                   // the full config as run (written to the run folder)
  std::vector<ProcessSpec> processes;
};

// Applies `key.sub=value` overrides (the value parsed as YAML) to `config`. Throws
// std::invalid_argument naming a malformed override.
void ApplyOverride(YAML::Node& config, const std::string& assignment);

// Reads the experiment file, applies overrides, fills every default, validates every
// field (unknown keys, bad kinds, bad numbers are errors naming the file and key), and
// builds the process commands. `bin_dir` holds the rig's binaries; `lcm_url` is used
// unless the file sets one; results go to `run_dir`; relative model paths are taken
// from `repo_root`.
Experiment LoadExperiment(const std::string& path, const std::vector<std::string>& overrides,
                          const std::string& bin_dir, const std::string& run_dir, const std::string& lcm_url,
                          const std::string& repo_root = ".");

// Writes every process's config section to its config_path (folders made). Throws
// std::runtime_error naming a file it cannot write.
void WriteProcessConfigs(const Experiment& experiment);

// A UDP port no socket on this host is bound to, for a run's own LCM URL, outside the
// kernel's ephemeral range (EphemeralPortRange) so no unbound sender is given it before
// the run binds it.
int PickFreeUdpPort();
// net.ipv4.ip_local_port_range (default 32768..60999 when it cannot be read).
std::pair<int, int> EphemeralPortRange();
// udpm://239.255.76.67:PORT?ttl=0&recv_buf_size=8 MiB (TTL 0: packets never leave the host).
std::string LocalLcmUrl(int port);

}  // namespace ems::launcher
