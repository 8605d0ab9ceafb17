#include "procs/runtime/launcher/experiment.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "lcmtypes/buses.h"
#include "learning/action_fuser.h"
#include "learning/config_archive.h"
#include "learning/latency_model.h"
#include "learning/model_manifest.h"
#include "learning/policy.h"
#include "learning/remote/websocket_config.h"
#include "learning/switcher.h"
#include "procs/runtime/launcher/shell.h"
#include "procs/runtime/launcher/supervisor.h"
#include "procs/runtime/launcher/yaml_archive.h"
#include "procs/runtime/node/channels.h"
#include "procs/runtime/node/impairment.h"
#include "procs/runtime/node/process_config.h"
#include "robot/osc_pose.h"
#include "sim/task.h"
#include "sim/world.h"

namespace ems::launcher {

namespace {

// Every process of the set, in start order (the runner last).
const std::vector<std::string>& ProcessNames() {
  static const std::vector<std::string> names = {"sim",      "renderer",    "state_estimator", "arm_driver", "fuser",
                                                 "switcher", "slow_policy", "fast_policy",     "runner"};
  return names;
}

// The defaults of the keys that are the experiment's own; the sections that are config
// structs are filled in from the structs by Defaults().
constexpr const char* kDefaultsText = R"(
experiment: experiment     # name: the run folder and results.json carry it
description: ""
system: ""                 # label of the system under test in results (e.g. S2, S1, fixed, EMS)
clock: lockstep            # lockstep | realtime
robot: panda               # the arm (robot/arm_model.h): panda | rm75; must be the one the tasks are set for
lcm_url: auto              # auto: a free port on 239.255.76.67 with ttl=lcm_ttl
lcm_ttl: 0                 # 0: packets never leave this network namespace; 1 (opt in): one hop, for
                           # processes on other hosts (hosts, processes.<name>.host)
hosts: {}                  # NAME: {netns: NS}: a host as a network namespace (ip netns add NS), joined
                           # to this one by a link of your own (e.g. a veth pair with multicast routes);
                           # or NAME: {ssh: USER@HOST, ssh_options: [-p, 2222, ...]}: a machine with the
                           # same install at the same path, reached by ssh without a password
lcm_buses: cameras         # cameras: CAMERAS (~100 KB a tick) on a port of its own, heard only by the
                           # policies, the sim and its own lcm-logger (log.CAMERAS.lcm); split: CAMERAS,
                           # SIM_STATE, ARM_JOINTS and JOINT_COMMAND each on a port of its own (fewer
                           # wake-ups); shared: every channel on lcm_url
lcm_bus_ports: {}          # CHANNEL: port for the buses above; empty: free ports, picked at launch
suite: spatial
tasks: []                  # empty: every task of the suite
trials: 1                  # episodes per task
seed_base: 100000          # evaluation seeds; data collection uses seeds below 100000
order: tasks               # tasks: all trials of a task, then the next; trials: trial k of every task, then k+1
fusion: ~                  # average actions at handoffs (the fuser's default)
render:                    # enabled (false: no renderer, no images), and the renderer's section
  enabled: true            # (procs::RendererProcessConfig: size, cameras, jpeg_quality, parallel_views,
                           # llvmpipe_threads), whose defaults are the struct's
slow_policy: {}            # learning::PolicyConfig's keys (kind, executable, redundant, model, websocket:
fast_policy: {}            # learning::WebsocketPolicyConfig, docs/remote_policies.md) and latency
                           # (learning::LatencyConfig: kind, mean_ms, std_ms, min_ms, file, order), all
                           # defaults from the structs; the slow slot executes 5 + 1 redundant
latency_seed: 0            # seeds the modelled latencies (with episode and decision)
while_waiting: ~           # while a modelled inference is pending the arm: holds, or continues with the queue
prefetch_ticks: ~          # continue: open the next decision when the queue holds this many actions or fewer
fast_prefetch_ticks: ~     # the same when the queue holds the fast system's actions (-1: prefetch_ticks)
overlap: ~                 # continue: a delivered chunk meets the queue's actions: incoming, linear or exponential
overlap_k: ~               # overlap: exponential: ACT's exp(-k i) weights
                           # (these four and fusion: procs::FuserProcessConfig's defaults)
arm_driver: {}             # the arm driver's section (procs::ArmDriverProcessConfig: watchdog_s, and
                           # perturbation {translation_std, rotation_std, seed}: DART disturbances for
                           # collecting demonstrations, off), defaults from the struct
switcher: {}               # learning::SwitcherConfig's keys (kind, every_k, slow_probability, seed, model:
                           # dqn/iql folder, train_dir: online dqn, slow_probabilities: random, one per
                           # episode, slow_bias: dqn/iql, added to the slow score), defaults from the struct
timeouts: {}               # rerequest_s, hold_after (the fuser's), stall_s, startup_s (the runner's),
                           # republish_s (the sim's): defaults from their process sections
restart: {}                # launcher::RestartPolicy's keys (when, backoff_initial_s, backoff_max_s,
                           # max_restarts, standby), defaults from the struct; standby (policies only):
                           # a loaded second instance takes over at once when the policy dies; auto:
                           # in the realtime clock only
processes: {}              # per process: {enabled, restart: {...}, flags: [...]}
log: {enabled: true, cameras: true, mirror: true, priority_boost: 5, mirror_priority_boost: 0, scheduling: batch}
                           # cameras: false leaves the CAMERAS frames out of log.lcm (~95 % of it);
                           # mirror: a second lcm-logger of the main URL and of each bus but CAMERAS, into
                           # mirror/log[.<CHANNEL>].lcm, from which every log reader fills the gap a killed
                           # logger leaves;
                           # priority_boost: nice levels the loggers run above the rig (0..19);
                           # mirror_priority_boost: the mirrors' (0..19);
                           # scheduling: batch runs every logger under SCHED_BATCH (a wake-up does not
                           # preempt the rig process that published; it reads its socket in batches),
                           # normal under SCHED_OTHER (LCM stamps each datagram with the kernel's
                           # arrival time, SO_TIMESTAMP, so a batched read logs the same times)
stop_grace_s: 3.0
)";

// The defaults of every field; the experiment file may only set keys that exist here.
YAML::Node Defaults() {
  YAML::Node defaults = YAML::Load(kDefaultsText);
  // The sections that are config structs take their defaults from them; keys the
  // launcher derives (the switcher's chunk length, latency and noise seeds) are left out.
  YAML::Node render;
  render["enabled"] = true;
  for (const auto& field : ConfigToYaml(procs::RendererProcessConfig())) render[field.first] = field.second;
  defaults["render"] = render;
  for (const bool slow : {true, false}) {
    learning::PolicyConfig policy;
    if (slow) {
      policy.executable_actions = learning::kSlowSlotExecutable;
      policy.redundant_actions = learning::kSlowSlotRedundant;
    }
    YAML::Node slot = ConfigToYaml(policy, {"noise_seed_offset", "resync_every_inference"});
    slot["latency"] = ConfigToYaml(learning::LatencyConfig(), {"seed"});
    defaults[slow ? "slow_policy" : "fast_policy"] = slot;
  }
  defaults["switcher"] = ConfigToYaml(learning::SwitcherConfig(), {"slow_chunk_length"});
  defaults["restart"] = ConfigToYaml(RestartPolicy());
  defaults["arm_driver"] = ConfigToYaml(procs::ArmDriverProcessConfig(), {"clock", "robot"});
  const procs::FuserProcessConfig fuser;
  const YAML::Node fuser_yaml = ConfigToYaml(fuser);
  for (const char* key : {"fusion", "while_waiting", "prefetch_ticks", "fast_prefetch_ticks", "overlap", "overlap_k"}) {
    defaults[key] = fuser_yaml[key];
  }
  const procs::RunnerProcessConfig runner;
  YAML::Node timeouts;
  timeouts["rerequest_s"] = fuser.rerequest_s;
  timeouts["hold_after"] = fuser.hold_after;
  timeouts["stall_s"] = runner.stall_timeout_s;
  timeouts["startup_s"] = runner.startup_timeout_s;
  timeouts["republish_s"] = procs::SimProcessConfig().republish_s;
  defaults["timeouts"] = timeouts;
  return defaults;
}

[[noreturn]] void Fail(const std::string& path, const std::string& key, const std::string& problem) {
  throw std::invalid_argument(path + ": " + key + ": " + problem);
}

// Merges `overlay` into `base` key by key; keys absent from `base` are errors, except
// under `open` maps (processes, lcm_bus_ports).
void Merge(YAML::Node base, const YAML::Node& overlay, const std::string& path, const std::string& prefix, bool open) {
  if (!overlay.IsMap()) Fail(path, prefix.empty() ? "(top)" : prefix, "expected a mapping");
  for (const auto& item : overlay) {
    const std::string key = item.first.as<std::string>();
    const std::string full = prefix.empty() ? key : prefix + "." + key;
    if (!open && !base[key]) Fail(path, full, "unknown key");
    YAML::Node target = base[key];
    if (!open && target.IsMap() && !item.second.IsMap()) Fail(path, full, "expected a mapping");
    // A websocket's image_keys (view -> observation key) name the views to send: the
    // file's map replaces the default one rather than adding to it.
    if (target.IsMap() && item.second.IsMap() && key != "image_keys") {
      Merge(target, item.second, path, full, key == "processes" || key == "lcm_bus_ports" || key == "hosts" || open);
    } else {
      base[key] = item.second;
    }
  }
}

template <typename T>
T Get(const YAML::Node& node, const std::string& path, const std::string& key) {
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    Fail(path, key, "cannot read '" + YAML::Dump(node) + "' as the expected type");
  }
}

bool IsPolicy(const std::string& process) { return process == "slow_policy" || process == "fast_policy"; }

RestartPolicy ReadRestart(const YAML::Node& node, const std::string& path, const std::string& key,
                          RestartPolicy policy) {
  if (!node || node.IsNull()) return policy;
  RefuseUnknownYamlKeys<RestartPolicy>(node, path, key);
  policy = ConfigFromYaml(node, path, key, policy);  // what the node leaves out stays as given
  if (policy.standby != "auto" && policy.standby != "true" && policy.standby != "false") {
    Fail(path, key + ".standby", "expected auto, true or false, got '" + policy.standby + "'");
  }
  if (policy.when != "never" && policy.when != "on-failure" && policy.when != "always") {
    Fail(path, key + ".when", "expected never, on-failure or always, got '" + policy.when + "'");
  }
  if (policy.backoff_initial_s <= 0 || policy.backoff_max_s < policy.backoff_initial_s) {
    Fail(path, key, "backoff must satisfy 0 < backoff_initial_s <= backoff_max_s");
  }
  return policy;
}

// A host of hosts: a network namespace of this machine, or a machine reached over ssh.
struct Host {
  std::string netns;                     // a network namespace of this machine (ip netns add), or
  std::string ssh;                       // USER@HOST of a machine with the same install at the same path
  std::vector<std::string> ssh_options;  // extra ssh options for it

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("netns", &netns);
    archive->Visit("ssh", &ssh);
    archive->Visit("ssh_options", &ssh_options);
  }
};

// A network namespace must exist (ip netns add), and an ssh host must answer (`ssh ...
// true`, 10 s at most), so that a typo is an error here and not a process that never answers.
Host ReadHost(const YAML::Node& node, const std::string& path, const std::string& key) {
  if (!node.IsMap()) Fail(path, key, "expected a mapping {netns: NS} or {ssh: USER@HOST, ssh_options: [...]}");
  RefuseUnknownYamlKeys<Host>(node, path, key);
  if (!node["netns"] == !node["ssh"]) Fail(path, key, "needs one of netns: NS or ssh: USER@HOST");
  Host host;
  if (node["netns"]) {
    if (node["ssh_options"]) Fail(path, key + ".ssh_options", "only an ssh host has ssh options");
    host.netns = Get<std::string>(node["netns"], path, key + ".netns");
    if (host.netns.empty() || host.netns == "." || host.netns == ".." || host.netns.find('/') != std::string::npos ||
        !std::filesystem::exists("/var/run/netns/" + host.netns)) {
      Fail(path, key + ".netns",
           "no network namespace '" + host.netns + "' (create it with: ip netns add " + host.netns + ")");
    }
    return host;
  }
  host.ssh = Get<std::string>(node["ssh"], path, key + ".ssh");
  if (host.ssh.empty() || host.ssh.front() == '-') Fail(path, key + ".ssh", "expected USER@HOST or HOST");
  if (node["ssh_options"]) {
    host.ssh_options = Get<std::vector<std::string>>(node["ssh_options"], path, key + ".ssh_options");
  }
  std::vector<std::string> probe = {"ssh", "-T", "-o", "BatchMode=yes", "-o", "ConnectTimeout=10"};
  probe.insert(probe.end(), host.ssh_options.begin(), host.ssh_options.end());
  probe.insert(probe.end(), {host.ssh, "--", "true"});
  int status = 0;
  std::string output = CommandOutput(ShellLine(probe) + " 2>&1 </dev/null", &status);
  while (!output.empty() && std::isspace(static_cast<unsigned char>(output.back()))) output.pop_back();
  if (status != 0) {
    Fail(path, key + ".ssh",
         "cannot run a command on " + host.ssh + " (" + ShellLine(probe) + " exited " + std::to_string(status) +
             (output.empty() ? "" : ": " + output) + ")");
  }
  return host;
}

std::map<std::string, Host> ReadHosts(const YAML::Node& node, const std::string& path) {
  std::map<std::string, Host> hosts;
  if (!node.IsMap()) Fail(path, "hosts", "expected a mapping NAME: {netns: NS} or NAME: {ssh: USER@HOST}");
  for (const auto& item : node) {
    const std::string name = item.first.as<std::string>();
    hosts[name] = ReadHost(item.second, path, "hosts." + name);
  }
  return hosts;
}

// processes.<policy>.network: the link between the rig and a policy on another host.
procs::ImpairmentConfig ReadNetwork(const YAML::Node& node, const std::string& path, const std::string& key) {
  if (!node.IsMap())
    Fail(path, key, "expected a mapping {delay_ms, jitter_ms, loss, duplicate, reorder, reorder_extra_ms, seed}");
  RefuseUnknownYamlKeys<procs::ImpairmentConfig>(node, path, key);
  const auto link = ConfigFromYaml<procs::ImpairmentConfig>(node, path, key);
  try {
    procs::ValidateImpairment(link);
  } catch (const std::invalid_argument& error) {
    Fail(path, key, error.what());
  }
  return link;
}

std::string Join(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& part : parts) out += (out.empty() ? "" : ",") + part;
  return out;
}

}  // namespace

std::string ProcessSpec::Placement() const {
  if (!netns.empty()) return "network namespace " + netns;
  if (!ssh_target.empty()) return "ssh " + ssh_target;
  return "";
}

void ApplyOverride(YAML::Node& config, const std::string& assignment) {
  const size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) {
    throw std::invalid_argument("--set expects key=value, got '" + assignment + "'");
  }
  const std::string key = assignment.substr(0, equals);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(equals + 1));
  } catch (const YAML::Exception& error) {
    throw std::invalid_argument("--set " + key + ": value is not YAML: " + error.what());
  }
  std::vector<std::string> parts;
  std::stringstream stream(key);
  std::string part;
  while (std::getline(stream, part, '.')) parts.push_back(part);
  // yaml-cpp nodes are handles: walking with a copy of each child edits the tree.
  YAML::Node node = config;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    if (!node[parts[i]] || !node[parts[i]].IsMap()) node[parts[i]] = YAML::Node(YAML::NodeType::Map);
    node.reset(node[parts[i]]);
  }
  node[parts.back()] = value;
}

namespace {

// Whether a UDP socket can be bound to `port` (0: any) without SO_REUSEADDR, i.e. no
// socket of this host holds it (an LCM receiver holds its port with SO_REUSEADDR, which
// a plain bind does not share); the port bound, or -1.
int BindUdpPort(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) throw std::runtime_error("cannot create a UDP socket to pick a port");
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_ANY);
  address.sin_port = htons(static_cast<uint16_t>(port));
  socklen_t length = sizeof(address);
  const bool bound = bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0 &&
                     getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0;
  close(fd);
  return bound ? ntohs(address.sin_port) : -1;
}

}  // namespace

std::pair<int, int> EphemeralPortRange() {
  std::pair<int, int> range{32768, 60999};  // Linux's default
  std::ifstream in("/proc/sys/net/ipv4/ip_local_port_range");
  int low = 0, high = 0;
  if (in >> low >> high && 0 < low && low <= high && high <= 65535) range = {low, high};
  return range;
}

int PickFreeUdpPort() {
  // Outside the kernel's ephemeral range: a port the kernel hands out (bind to port 0) is
  // free only until it gives the same port to the next socket that sends before binding
  // -- every LCM publisher's -- and a concurrent run's LCM bind then fails with "Address
  // already in use" (seen once in the suite, 2026-12-25). Candidates: 10000 up to the
  // range's start and from its end to 65535, tried at random.
  const auto [low, high] = EphemeralPortRange();
  const int below = std::max(0, low - 10000), above = std::max(0, 65535 - high);  // candidates either side
  std::mt19937 random(std::random_device{}() ^ static_cast<unsigned>(getpid()));
  for (int attempt = 0; attempt < 200 && below + above > 0; ++attempt) {
    const int k = std::uniform_int_distribution<int>(0, below + above - 1)(random);
    const int port = k < below ? 10000 + k : high + 1 + (k - below);
    if (BindUdpPort(port) == port) return port;
  }
  const int port = BindUdpPort(0);  // every candidate taken: one the kernel picks
  if (port < 0) throw std::runtime_error("cannot bind a UDP socket to pick a port");
  return port;
}

std::string LocalLcmUrl(int port) {
  // A large receive buffer (capped by net.core.rmem_max, which ./ems raises as root):
  // with ~10 processes on 2 cores a receiver can be descheduled for several 100 KB
  // camera frames, and lcm-logger must not drop any of them.
  return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0&recv_buf_size=8388608";
}

namespace {

// What LoadExperiment's steps share. `config` (defaults <- file <- overrides) is completed
// as it is resolved (absolute model paths, the URL and ports used) and is written to the
// run folder as run.
struct Resolution {
  std::string path;  // the experiment file, for messages
  YAML::Node config;
  std::string bin_dir, run_dir, repo_root;
  std::set<int> taken_ports = {0};  // no second bus or link may use these
  std::map<std::string, Host> hosts;
};

// The episodes the runner plays.
struct RunPlan {
  std::string suite, order, robot;
  int num_arms = 1;  // of every task of the plan
  std::vector<std::string> tasks;
  int trials = 0;
  long long seed_base = 0;
};

std::string RepoPath(const Resolution& r, const std::string& relative) {
  return !relative.empty() && relative.front() != '/' ? r.repo_root + "/" + relative : relative;
}

YAML::Node ReadConfig(const std::string& path, const std::vector<std::string>& overrides) {
  YAML::Node file;
  try {
    file = YAML::LoadFile(path);
  } catch (const YAML::Exception& error) {
    throw std::invalid_argument("cannot read experiment " + path + ": " + error.what());
  }
  if (file.IsNull()) file = YAML::Node(YAML::NodeType::Map);
  for (const std::string& assignment : overrides) ApplyOverride(file, assignment);
  YAML::Node config = Defaults();
  Merge(config, file, path, "", false);
  return config;
}

// lcm_url and lcm_ttl: the run's URL ("auto": the launcher's free port).
std::string ResolveUrl(Resolution& r, const std::string& lcm_url) {
  const std::string url = Get<std::string>(r.config["lcm_url"], r.path, "lcm_url");
  std::string resolved = url == "auto" ? lcm_url : url;
  const int ttl = Get<int>(r.config["lcm_ttl"], r.path, "lcm_ttl");
  if (ttl != 0 && ttl != 1) Fail(r.path, "lcm_ttl", "must be 0 (this host only) or 1 (one hop to another host)");
  if (url == "auto" && ttl == 1) {
    const size_t at = resolved.find("ttl=0");
    if (at != std::string::npos) resolved.replace(at, 5, "ttl=1");
  }
  r.config["lcm_url"] = resolved;
  return resolved;
}

// lcm_buses and lcm_bus_ports: the channels on a port of their own.
std::map<std::string, int> ResolveBuses(Resolution& r, const std::string& url) {
  const std::string bus_mode = Get<std::string>(r.config["lcm_buses"], r.path, "lcm_buses");
  std::vector<std::string> own_bus;
  // A channel may leave the shared bus only when each of its readers matches it to the
  // others by episode and tick, never by the order of arrival, which only one socket
  // keeps. split moves the per-tick channels with few readers: SIM_STATE (the renderer,
  // planners), ARM_JOINTS (the estimator, the driver, which keeps a command that comes
  // before its tick's joints) and JOINT_COMMAND (the sim). ROBOT_STATE and ARM_COMMAND
  // stay: the fuser, switcher and runner read them with the decision channels in order.
  if (bus_mode == "cameras") {
    own_bus = {procs::channels::kCameras};
  } else if (bus_mode == "split") {
    own_bus = {procs::channels::kCameras, procs::channels::kSimState, procs::channels::kArmJoints,
               procs::channels::kJointCommand};
  } else if (bus_mode != "shared") {
    Fail(r.path, "lcm_buses", "expected cameras, split or shared, got '" + bus_mode + "'");
  }
  const auto given_ports = Get<std::map<std::string, int>>(r.config["lcm_bus_ports"], r.path, "lcm_bus_ports");
  // Never the run's own port: a bus must be a group of its own.
  if (!own_bus.empty()) r.taken_ports.insert(buses::PortOf(url));
  std::map<std::string, int> bus_ports;
  for (const std::string& channel : own_bus) {
    const auto given = given_ports.find(channel);
    int port = given != given_ports.end() ? given->second : 0;
    if (given != given_ports.end() && (port < 1 || port > 65535)) {
      Fail(r.path, "lcm_bus_ports." + channel, "must be a port 1..65535");
    }
    while (port == 0 || (given == given_ports.end() && r.taken_ports.count(port))) port = PickFreeUdpPort();
    r.taken_ports.insert(port);
    bus_ports[channel] = port;
  }
  for (const auto& [channel, port] : given_ports) {
    if (!bus_ports.count(channel)) {
      Fail(r.path, "lcm_bus_ports." + channel, "is not on a bus of its own under lcm_buses: " + bus_mode);
    }
  }
  YAML::Node recorded_ports(YAML::NodeType::Map);
  for (const auto& [channel, port] : bus_ports) recorded_ports[channel] = port;
  r.config["lcm_bus_ports"] = recorded_ports;
  return bus_ports;
}

RunPlan ReadRunPlan(const Resolution& r) {
  RunPlan plan;
  plan.suite = Get<std::string>(r.config["suite"], r.path, "suite");
  plan.tasks = Get<std::vector<std::string>>(r.config["tasks"], r.path, "tasks");
  if (plan.tasks.empty() && sim::TasksInSuite(plan.suite).empty()) {
    Fail(r.path, "suite", "no tasks in suite '" + plan.suite + "'");
  }
  for (const std::string& task : plan.tasks) {
    try {
      sim::FindTask(task);
    } catch (const std::invalid_argument& error) {
      Fail(r.path, "tasks", error.what());
    }
  }
  plan.robot = Get<std::string>(r.config["robot"], r.path, "robot");
  try {
    robot::ArmByName(plan.robot);
  } catch (const std::invalid_argument& error) {
    Fail(r.path, "robot", error.what());
  }
  std::vector<const sim::TaskSpec*> tasks = sim::TasksInSuite(plan.suite);
  if (!plan.tasks.empty()) {
    tasks.clear();
    for (const std::string& task : plan.tasks) tasks.push_back(&sim::FindTask(task));
  }
  for (const sim::TaskSpec* task : tasks) {
    if (task->num_arms != tasks.front()->num_arms) {
      Fail(r.path, plan.tasks.empty() ? "suite" : "tasks",
           "tasks " + tasks.front()->name + " and " + task->name + " have different numbers of arms");
    }
    if (task->robot != plan.robot) {
      Fail(r.path, "robot",
           "task " + task->name + " is set for robot " + task->robot + ", the experiment for " + plan.robot);
    }
  }
  plan.num_arms = tasks.front()->num_arms;
  plan.trials = Get<int>(r.config["trials"], r.path, "trials");
  if (plan.trials < 1) Fail(r.path, "trials", "must be at least 1");
  plan.seed_base = Get<long long>(r.config["seed_base"], r.path, "seed_base");
  plan.order = Get<std::string>(r.config["order"], r.path, "order");
  if (plan.order != "tasks" && plan.order != "trials") {
    Fail(r.path, "order", "must be tasks or trials, got '" + plan.order + "'");
  }
  return plan;
}

// <slot>.latency (merged over LatencyConfig's defaults): a valid model, its trace file
// taken from the repository and recorded so in config.yaml.
void ResolveLatency(Resolution& r, const char* slot) {
  const std::string key = std::string(slot) + ".latency";
  learning::LatencyConfig model = ConfigFromYaml<learning::LatencyConfig>(r.config[slot]["latency"], r.path, key);
  model.file = RepoPath(r, model.file);
  r.config[slot]["latency"]["file"] = model.file;
  try {
    learning::LatencyModel check(model);
  } catch (const std::invalid_argument& error) {
    Fail(r.path, std::string(slot), error.what());
  }
}

// slow_policy or fast_policy: the policy must load here (a missing or mismatched model
// is an error before anything starts), and its latency model be valid.
learning::PolicyConfig ResolvePolicySlot(Resolution& r, const char* slot) {
  learning::PolicyConfig defaults;
  // Two experts in one rig draw different waypoints.
  defaults.noise_seed_offset = std::string(slot) == "fast_policy" ? learning::kFastSlotExpertSeedOffset : 0;
  learning::PolicyConfig policy = ConfigFromYaml(r.config[slot], r.path, slot, defaults);
  policy.model_path = RepoPath(r, policy.model_path);
  r.config[slot]["model"] = policy.model_path;
  try {
    learning::MakePolicy(policy);
  } catch (const std::exception& error) {
    Fail(r.path, slot, error.what());
  }
  ResolveLatency(r, slot);
  return policy;
}

// The fuser's section: while_waiting, prefetch and overlap checked against each other
// and the clock, the timeouts and each slot's latency model (ResolveLatency checked them).
procs::FuserProcessConfig ReadFuserConfig(const Resolution& r, const std::string& clock) {
  procs::FuserProcessConfig f;
  f.clock = clock;
  f.while_waiting = Get<std::string>(r.config["while_waiting"], r.path, "while_waiting");
  if (f.while_waiting != "hold" && f.while_waiting != "continue") {
    Fail(r.path, "while_waiting",
         "expected hold (the arm stands still while a modelled inference is pending) or "
         "continue (it executes what the queue still holds), got '" +
             f.while_waiting + "'");
  }
  if (f.while_waiting == "continue" && clock != "lockstep") {
    Fail(r.path, "while_waiting", "continue is built for the lockstep clock only so far");
  }
  f.prefetch_ticks = Get<int>(r.config["prefetch_ticks"], r.path, "prefetch_ticks");
  if (f.prefetch_ticks < 0) Fail(r.path, "prefetch_ticks", "must be >= 0");
  f.fast_prefetch_ticks = Get<int>(r.config["fast_prefetch_ticks"], r.path, "fast_prefetch_ticks");
  if (f.fast_prefetch_ticks < -1) Fail(r.path, "fast_prefetch_ticks", "must be >= 0, or -1 for prefetch_ticks");
  for (const auto& [key, ticks] : {std::pair<const char*, int>{"prefetch_ticks", f.prefetch_ticks},
                                   std::pair<const char*, int>{"fast_prefetch_ticks", f.fast_prefetch_ticks}}) {
    if (ticks > 0 && f.while_waiting != "continue") {
      Fail(r.path, key, "needs while_waiting: continue (a hold arm has no queue left to run while waiting)");
    }
  }
  f.overlap = Get<std::string>(r.config["overlap"], r.path, "overlap");
  try {
    learning::ParseOverlapMerge(f.overlap);
  } catch (const std::invalid_argument& error) {
    Fail(r.path, "overlap", error.what());
  }
  f.overlap_k = Get<double>(r.config["overlap_k"], r.path, "overlap_k");
  if (!(f.overlap_k >= 0.0) || !std::isfinite(f.overlap_k)) Fail(r.path, "overlap_k", "must be a finite number >= 0");
  const long long latency_seed = Get<long long>(r.config["latency_seed"], r.path, "latency_seed");
  if (latency_seed < 0) Fail(r.path, "latency_seed", "must be >= 0");
  f.fusion = Get<bool>(r.config["fusion"], r.path, "fusion");
  f.rerequest_s = Get<double>(r.config["timeouts"]["rerequest_s"], r.path, "timeouts.rerequest_s");
  f.hold_after = Get<int>(r.config["timeouts"]["hold_after"], r.path, "timeouts.hold_after");
  for (const bool slow : {true, false}) {
    const char* slot = slow ? "slow_policy" : "fast_policy";
    learning::LatencyConfig& model = slow ? f.slow_latency : f.fast_latency;
    model = ConfigFromYaml<learning::LatencyConfig>(r.config[slot]["latency"], r.path, std::string(slot) + ".latency");
    model.seed = static_cast<uint64_t>(latency_seed) * 2 + (slow ? 1 : 0);  // the two slots draw independently
  }
  return f;
}

// switcher: it must be constructible here (a missing model is an error before start-up).
learning::SwitcherConfig ResolveSwitcher(Resolution& r, const learning::PolicyConfig& slow_policy,
                                         const RunPlan& plan) {
  YAML::Node node = r.config["switcher"];
  if (node["seed"] && node["seed"].IsScalar() && node["seed"].as<std::string>().rfind('-', 0) == 0) {
    Fail(r.path, "switcher.seed", "must be >= 0");
  }
  learning::SwitcherConfig switcher = ConfigFromYaml<learning::SwitcherConfig>(node, r.path, "switcher");
  switcher.slow_chunk_length = slow_policy.executable_actions;
  switcher.model_dir = RepoPath(r, switcher.model_dir);
  switcher.train_dir = RepoPath(r, switcher.train_dir);
  node["model"] = switcher.model_dir;
  node["train_dir"] = switcher.train_dir;
  std::unique_ptr<learning::Switcher> made;
  try {
    made = learning::MakeSwitcher(switcher);
  } catch (const std::exception& error) {
    Fail(r.path, "switcher", error.what());
  }
  // A learned switcher's state is of the arms (and robot) it was trained on.
  const std::string source = switcher.train_dir.empty() ? switcher.model_dir : switcher.train_dir;
  if (made->state_arms() > 0 && made->state_arms() != plan.num_arms) {
    Fail(r.path, "switcher",
         source + " reads the state of " + std::to_string(made->state_arms()) + " arm(s), the tasks have " +
             std::to_string(plan.num_arms) + " (a two-arm switcher has the state group arm1)");
  }
  if (!made->state_robot().empty() && made->state_robot() != plan.robot) {
    Fail(r.path, "switcher",
         source + " normalises the state for robot " + made->state_robot() + ", the experiment is " + plan.robot);
  }
  return switcher;
}

// processes.<name>: known processes, known keys, hosts that exist, the ones the rig needs.
void ValidateProcesses(const Resolution& r, const std::string& url) {
  for (const auto& item : r.config["processes"]) {
    const std::string name = item.first.as<std::string>();
    const std::string where = "processes." + name;
    bool known = false;
    for (const std::string& process : ProcessNames()) known = known || process == name;
    if (!known) Fail(r.path, where, "unknown process (known: " + Join(ProcessNames()) + ")");
    if (!item.second.IsMap()) Fail(r.path, where, "expected a mapping {enabled, restart, flags}");
    const bool policy = IsPolicy(name);
    for (const auto& field : item.second) {
      const std::string key = field.first.as<std::string>();
      if (key == "network" && !policy) {
        Fail(r.path, where + ".network", "only a policy (slow_policy, fast_policy) can sit behind a link");
      }
      if (key != "enabled" && key != "restart" && key != "flags" && key != "network" && key != "host") {
        Fail(r.path, where + "." + key,
             std::string("unknown key (known: enabled, restart, flags, host") + (policy ? ", network)" : ")"));
      }
      if (key == "host") {
        const std::string host = Get<std::string>(field.second, r.path, where + ".host");
        if (!r.hosts.count(host)) Fail(r.path, where + ".host", "no host '" + host + "' under hosts");
        if (name == "runner") Fail(r.path, "processes.runner.host", "the runner stays with the launcher");
        if (url.find("ttl=0") != std::string::npos || url.find("ttl=") == std::string::npos) {
          Fail(r.path, where + ".host",
               "a process on another host needs lcm_ttl: 1, or ttl=1 in an explicit lcm_url (with TTL 0 no packet "
               "leaves this namespace)");
        }
      }
    }
    if (policy && item.second["network"]) ReadNetwork(item.second["network"], r.path, where + ".network");
    // Without these the rig cannot run an episode: the runner would re-send RESET forever.
    static const std::set<std::string> kRequired = {"sim",   "state_estimator", "arm_driver",
                                                    "fuser", "switcher",        "runner"};
    if (kRequired.count(name) && item.second["enabled"] &&
        !Get<bool>(item.second["enabled"], r.path, where + ".enabled")) {
      Fail(r.path, where + ".enabled", "the rig cannot run without its " + name);
    }
  }
}

void ValidateTimeouts(const Resolution& r) {
  const YAML::Node& timeouts = r.config["timeouts"];
  for (const char* key : {"rerequest_s", "stall_s", "startup_s", "republish_s"}) {
    const double seconds = Get<double>(timeouts[key], r.path, std::string("timeouts.") + key);
    if (!(seconds > 0)) Fail(r.path, std::string("timeouts.") + key, "must be > 0 s, got " + std::to_string(seconds));
  }
  if (Get<int>(timeouts["hold_after"], r.path, "timeouts.hold_after") < 1) {
    Fail(r.path, "timeouts.hold_after", "must be at least 1 re-request");
  }
}

// The renderer's section: render (merged over RendererProcessConfig's defaults).
procs::RendererProcessConfig RendererConfig(const Resolution& r) {
  return ConfigFromYaml<procs::RendererProcessConfig>(r.config["render"], r.path, "render");
}

// render: sizes in range and cameras the scene has.
void ValidateRender(const Resolution& r, const RunPlan& plan) {
  const procs::RendererProcessConfig render = RendererConfig(r);
  if (render.size < 16 || render.size > 1024) {
    Fail(r.path, "render.size", "must be 16..1024 px, got " + std::to_string(render.size));
  }
  if (render.llvmpipe_threads < 0 || render.llvmpipe_threads > 16) {
    Fail(r.path, "render.llvmpipe_threads", "must be 0..16");
  }
  if (render.jpeg_quality < 0 || render.jpeg_quality > 100) {
    Fail(r.path, "render.jpeg_quality", "must be 0 (raw RGB) or 1..100");
  }
  const std::vector<std::string>& cameras = render.cameras;
  if (cameras.empty()) Fail(r.path, "render.cameras", "name at least one camera");
  const sim::World scene(plan.tasks.empty() ? *sim::TasksInSuite(plan.suite).front()
                                            : sim::FindTask(plan.tasks.front()));
  std::vector<std::string> known_cameras;
  for (int i = 0; i < scene.model().ncam; ++i) known_cameras.push_back(mj_id2name(&scene.model(), mjOBJ_CAMERA, i));
  for (const std::string& camera : cameras) {
    if (mj_name2id(&scene.model(), mjOBJ_CAMERA, camera.c_str()) < 0) {
      Fail(r.path, "render.cameras", "no camera '" + camera + "' in the scene (known: " + Join(known_cameras) + ")");
    }
  }
}

// What LoadExperiment's command builders need beyond the Resolution.
struct Resolved {
  std::string clock;
  bool render_enabled = false;
  RunPlan plan;
  procs::FuserProcessConfig fuser;
  learning::SwitcherConfig switcher;
  learning::PolicyConfig slow_policy, fast_policy;
};

procs::RunnerProcessConfig RunnerConfig(const Resolution& r, const Resolved& s, const std::string& experiment,
                                        const std::vector<std::string>& expected) {
  const YAML::Node& t = r.config["timeouts"];
  procs::RunnerProcessConfig c;
  c.experiment = experiment;
  c.system = Get<std::string>(r.config["system"], r.path, "system");
  c.clock = s.clock;
  c.out = r.run_dir + "/results.json";
  c.suite = s.plan.suite;
  c.tasks = s.plan.tasks;
  c.trials = s.plan.trials;
  c.seed_base = s.plan.seed_base;
  c.order = s.plan.order;
  c.expect = expected;
  if (!s.switcher.train_dir.empty()) c.await_learner = "switcher";
  c.startup_timeout_s = Get<double>(t["startup_s"], r.path, "timeouts.startup_s");
  c.stall_timeout_s = Get<double>(t["stall_s"], r.path, "timeouts.stall_s");
  return c;
}

// The command of one rig process, without its transport flags: its binary, and for the
// processes that ProcessConfig configures, nothing else (--config is added after).
std::vector<std::string> ProcessArgv(const Resolution& r, const Resolved& s, const std::string& name) {
  std::vector<std::string> argv = {r.bin_dir + (IsPolicy(name) ? "/ems_policy" : "/ems_" + name)};
  if (name == "state_estimator") argv.insert(argv.end(), {"--robot", s.plan.robot});
  return argv;
}

// The section a process receives as its --config file (null: configured by flags).
nlohmann::json ProcessConfig(const Resolution& r, const Resolved& s, const std::string& name,
                             const std::string& experiment, const std::vector<std::string>& expected) {
  if (name == "sim") {
    procs::SimProcessConfig c;
    c.clock = s.clock;
    c.republish_s = Get<double>(r.config["timeouts"]["republish_s"], r.path, "timeouts.republish_s");
    c.wait_cameras = s.render_enabled && s.clock == "lockstep";  // a tick advances once its images are out
    return learning::ConfigToJson(c);
  }
  if (name == "renderer") return learning::ConfigToJson(RendererConfig(r));
  if (name == "arm_driver") {
    auto c = ConfigFromYaml<procs::ArmDriverProcessConfig>(r.config["arm_driver"], r.path, "arm_driver");
    c.clock = s.clock;
    c.robot = s.plan.robot;
    if (c.perturbation.translation_std < 0 || c.perturbation.rotation_std < 0) {
      Fail(r.path, "arm_driver.perturbation", "translation_std and rotation_std must be >= 0");
    }
    if (!(c.watchdog_s > 0)) Fail(r.path, "arm_driver.watchdog_s", "must be > 0 s");
    return learning::ConfigToJson(c);
  }
  if (name == "fuser") return learning::ConfigToJson(s.fuser);
  if (name == "switcher") return learning::ConfigToJson(s.switcher);
  if (IsPolicy(name)) {
    procs::PolicyProcessConfig c;
    c.clock = s.clock;
    c.slot = name == "slow_policy" ? "slow" : "fast";
    c.policy = name == "slow_policy" ? s.slow_policy : s.fast_policy;
    return learning::ConfigToJson(c);
  }
  if (name == "runner") return learning::ConfigToJson(RunnerConfig(r, s, experiment, expected));
  return nullptr;
}

// A policy on a host of its own: its own port (and bus ports) of the group, and a relay
// between it and the rig that impairs every datagram (procs/nodes/relay_node.cc). Sets the
// policy's *url and *buses.
ProcessSpec LinkRelay(Resolution& r, const std::string& name, const procs::ImpairmentConfig& link,
                      const std::string& rig_url, const std::map<std::string, int>& rig_buses,
                      const RestartPolicy& restart, std::string* url, std::map<std::string, int>* buses) {
  const auto free_port = [&r] {
    int port = 0;
    while (port == 0 || r.taken_ports.count(port)) port = PickFreeUdpPort();
    r.taken_ports.insert(port);
    return port;
  };
  r.taken_ports.insert(buses::PortOf(rig_url));
  for (const auto& [channel, port] : rig_buses) r.taken_ports.insert(port);
  *url = buses::WithPort(rig_url, free_port());
  for (auto& [channel, port] : *buses) port = free_port();
  ProcessSpec relay;
  relay.name = name + "_link";
  relay.restart = restart;
  procs::RelayProcessConfig c;
  c.to_remote = {procs::channels::kTask,     procs::channels::kSwitchDecision, procs::channels::kRobotState,
                 procs::channels::kSimState, procs::channels::kCameras,        procs::channels::kFuserQueue};
  c.from_remote = {name == "slow_policy" ? procs::channels::kActionSlow : procs::channels::kActionFast,
                   procs::channels::kProcessStatus};
  c.link = link;
  c.stats = r.run_dir + "/" + relay.name + ".json";
  relay.config = learning::ConfigToJson(c);
  relay.config_path = r.run_dir + "/config/" + relay.name + ".json";
  relay.argv = {r.bin_dir + "/ems_relay", "--config", relay.config_path, "--lcm-url", rig_url,
                "--remote-url",           *url,       "--name",          relay.name};
  if (!rig_buses.empty()) {
    relay.argv.insert(relay.argv.end(),
                      {"--lcm-buses", buses::Format(rig_buses), "--remote-buses", buses::Format(*buses)});
  }
  return relay;
}

// log.<key>: nice levels above the rig, 0..19.
int Boost(const Resolution& r, const std::string& key) {
  const int boost = Get<int>(r.config["log"][key], r.path, "log." + key);
  if (boost < 0 || boost > 19) Fail(r.path, "log." + key, "must be 0..19 nice levels");
  return boost;
}

// The stock lcm-logger of the main URL, its mirror, and one per bus of its own.
std::vector<ProcessSpec> Loggers(const Resolution& r, const Experiment& experiment, const RestartPolicy& restart) {
  const std::string& url = experiment.lcm_url;
  ProcessSpec logger;
  logger.name = "lcm-logger";
  logger.is_logger = true;
  logger.priority_boost = Boost(r, "priority_boost");
  const std::string scheduling = Get<std::string>(r.config["log"]["scheduling"], r.path, "log.scheduling");
  if (scheduling != "batch" && scheduling != "normal") Fail(r.path, "log.scheduling", "must be batch or normal");
  logger.batch_scheduling = scheduling == "batch";
  // A killed logger is respawned like any process; the supervisor points the new one at
  // a new part (log.part<k>.lcm), which every log reader merges with log.lcm. It flushes
  // every 20 ms, so a kill -9 loses at most that much besides the respawn gap.
  logger.restart = restart;
  logger.argv = {"lcm-logger", "--lcm-url=" + url, "--force", "--quiet", "--flush-interval=20", r.run_dir + "/log.lcm"};
  const bool cameras = Get<bool>(r.config["log"]["cameras"], r.path, "log.cameras");
  if (!cameras && !experiment.bus_ports.count(procs::channels::kCameras)) {
    // LCM anchors the pattern (^...$) and matches it with GLib's PCRE regexes.
    logger.argv.insert(logger.argv.end() - 1, "--channel=(?!" + std::string(procs::channels::kCameras) + "$).*");
  }
  std::vector<ProcessSpec> loggers = {logger};
  // A redundant logger of the main URL, and of each bus but the camera frames': a killed
  // logger's gap (unflushed events and the respawn) is in the mirror, and LcmLogReader
  // fills it from there.
  const bool mirrored = Get<bool>(r.config["log"]["mirror"], r.path, "log.mirror");
  // The mirrors are redundant: at the rig's priority by default, so a free core goes to
  // the rig and the main logger first (docs/architecture.md, "Cost of distribution").
  // Each still gets its fair share; a mirror 19 nice levels below the rig lost 30 % of
  // its events beside a training, so that is not offered.
  const int mirror_boost = Boost(r, "mirror_priority_boost");
  // The mirror of `main`, logging into mirror/<its file's name>.
  const auto mirror_of = [&](const ProcessSpec& main, const std::string& file_name) {
    ProcessSpec mirror = main;
    mirror.name = "lcm-logger-mirror" + main.name.substr(std::string("lcm-logger").size());
    mirror.priority_boost = mirror_boost;
    mirror.argv.back() = r.run_dir + "/mirror/" + file_name;
    return mirror;
  };
  if (mirrored) loggers.push_back(mirror_of(logger, "log.lcm"));
  // One stock lcm-logger per bus of its own, into log.<CHANNEL>.lcm.
  for (const auto& [channel, port] : experiment.bus_ports) {
    if (channel == procs::channels::kCameras && !cameras) continue;
    ProcessSpec bus_logger = logger;
    bus_logger.name = "lcm-logger-" + channel;
    bus_logger.argv = {"lcm-logger",          "--lcm-url=" + buses::WithPort(url, port), "--force", "--quiet",
                       "--flush-interval=20", r.run_dir + "/log." + channel + ".lcm"};
    loggers.push_back(bus_logger);
    if (mirrored && channel != procs::channels::kCameras)
      loggers.push_back(mirror_of(bus_logger, "log." + channel + ".lcm"));
  }
  return loggers;
}

// Every enabled rig process (and the relay of a policy behind a link), in start order.
void AddProcesses(Resolution& r, const Resolved& s, const RestartPolicy& restart, Experiment& experiment) {
  const YAML::Node processes = r.config["processes"];
  std::vector<std::string> expected;  // the heartbeats the runner waits for
  for (const std::string& name : ProcessNames()) {
    const YAML::Node overrides_node = processes[name];
    const std::string where = "processes." + name;
    const bool enabled = overrides_node && overrides_node["enabled"]
                             ? Get<bool>(overrides_node["enabled"], r.path, where + ".enabled")
                             : (name != "renderer" || s.render_enabled);
    if (!enabled) continue;
    ProcessSpec spec;
    spec.name = name;
    spec.is_runner = name == "runner";
    if (overrides_node && overrides_node["host"]) {
      const Host& host = r.hosts.at(overrides_node["host"].as<std::string>());
      spec.netns = host.netns;
      spec.ssh_target = host.ssh;
      spec.ssh_options = host.ssh_options;
    }
    spec.restart =
        ReadRestart(overrides_node ? overrides_node["restart"] : YAML::Node(), r.path, where + ".restart", restart);
    const bool is_policy = IsPolicy(name);
    if (!is_policy && overrides_node && overrides_node["restart"] && overrides_node["restart"]["standby"] &&
        spec.restart.standby == "true") {
      Fail(r.path, where + ".restart.standby", "only a policy (slow_policy, fast_policy) has a standby");
    }
    // A standby waits for SIGUSR1, which cannot reach a process behind ssh.
    if (!spec.ssh_target.empty() && overrides_node && overrides_node["restart"] &&
        overrides_node["restart"]["standby"] && spec.restart.standby == "true") {
      Fail(r.path, where + ".restart.standby", "a process on an ssh host has no standby");
    }
    spec.standby = is_policy && spec.ssh_target.empty() &&
                   (spec.restart.standby == "true" || (spec.restart.standby == "auto" && s.clock == "realtime"));
    spec.argv = ProcessArgv(r, s, name);
    spec.config = ProcessConfig(r, s, name, experiment.name, expected);
    if (!spec.config.is_null()) {
      spec.config_path = r.run_dir + "/config/" + name + ".json";
      spec.argv.insert(spec.argv.end(), {"--config", spec.config_path});
    }
    std::string url = experiment.lcm_url;
    std::map<std::string, int> process_buses = experiment.bus_ports;
    if (overrides_node && overrides_node["network"]) {
      const procs::ImpairmentConfig link = ReadNetwork(overrides_node["network"], r.path, where + ".network");
      ProcessSpec relay =
          LinkRelay(r, name, link, experiment.lcm_url, experiment.bus_ports, spec.restart, &url, &process_buses);
      expected.push_back(relay.name);
      experiment.processes.push_back(relay);
    }
    spec.argv.insert(spec.argv.end(), {"--lcm-url", url, "--name", name});
    if (!process_buses.empty()) spec.argv.insert(spec.argv.end(), {"--lcm-buses", buses::Format(process_buses)});
    if (overrides_node && overrides_node["flags"]) {
      for (const std::string& flag : Get<std::vector<std::string>>(overrides_node["flags"], r.path, where + ".flags")) {
        spec.argv.push_back(flag);
      }
    }
    if (!spec.is_runner) expected.push_back(name);
    experiment.processes.push_back(spec);
  }
}

}  // namespace

Experiment LoadExperiment(const std::string& path, const std::vector<std::string>& overrides,
                          const std::string& bin_dir, const std::string& run_dir, const std::string& lcm_url,
                          const std::string& repo_root) {
  Resolution r;
  r.path = path;
  r.config = ReadConfig(path, overrides);
  r.bin_dir = bin_dir;
  r.run_dir = run_dir;
  r.repo_root = repo_root;
  Experiment experiment;
  experiment.name = Get<std::string>(r.config["experiment"], path, "experiment");
  experiment.clock = Get<std::string>(r.config["clock"], path, "clock");
  if (experiment.clock != "lockstep" && experiment.clock != "realtime") {
    Fail(path, "clock", "expected lockstep or realtime, got '" + experiment.clock + "'");
  }
  experiment.lcm_url = ResolveUrl(r, lcm_url);
  r.hosts = ReadHosts(r.config["hosts"], path);
  experiment.bus_ports = ResolveBuses(r, experiment.lcm_url);
  experiment.stop_grace_s = Get<double>(r.config["stop_grace_s"], path, "stop_grace_s");

  // Validate what the processes would otherwise only reject after start-up.
  Resolved s;
  s.clock = experiment.clock;
  s.plan = ReadRunPlan(r);
  s.slow_policy = ResolvePolicySlot(r, "slow_policy");
  s.fast_policy = ResolvePolicySlot(r, "fast_policy");
  s.fuser = ReadFuserConfig(r, experiment.clock);
  s.fuser.action_dim = robot::kSingleArmActionDim * s.plan.num_arms;  // 7 per arm
  // A model file acts for the arms it was trained for (its manifest's action_dim);
  // remote policies act for one arm.
  for (const auto& [slot, policy] :
       {std::make_pair("slow_policy", &s.slow_policy), std::make_pair("fast_policy", &s.fast_policy)}) {
    if (policy->kind == "ems-model" || policy->kind == "torchscript") {
      int action_dim = 0, action_lead = 0;
      try {
        const learning::ModelManifest manifest = learning::ReadManifest(policy->model_path);
        action_dim = manifest.action_dim;
        action_lead = manifest.action_lead;
      } catch (const std::exception& error) {
        Fail(path, std::string(slot) + ".model", error.what());
      }
      // A model trained to predict from an observation `action_lead` ticks old acts for a
      // queue that runs on while it computes; an arm that holds meanwhile would run its
      // chunk that many ticks late.
      if (action_lead > 0 && s.fuser.while_waiting != "continue") {
        Fail(path, std::string(slot) + ".model",
             policy->model_path + " predicts from " + std::to_string(action_lead) +
                 " ticks ahead of its observation (manifest action_lead, ems train --target-shift): it needs "
                 "while_waiting: continue with prefetch_ticks");
      }
      (std::string(slot) == "slow_policy" ? s.fuser.slow_action_lead : s.fuser.fast_action_lead) = action_lead;
      if (action_dim != s.fuser.action_dim) {
        Fail(path, std::string(slot) + ".model",
             policy->model_path + " acts for " + std::to_string(action_dim / 7) + " arm(s), the tasks have " +
                 std::to_string(s.plan.num_arms));
      }
    } else if (s.plan.num_arms > 1 && policy->kind != "expert") {
      Fail(path, std::string(slot) + ".kind",
           "a task of " + std::to_string(s.plan.num_arms) +
               " arms needs kind expert, ems-model or torchscript (14-D actions); got " + policy->kind);
    }
  }
  s.switcher = ResolveSwitcher(r, s.slow_policy, s.plan);
  const RestartPolicy restart = ReadRestart(r.config["restart"], path, "restart", RestartPolicy());
  ValidateProcesses(r, experiment.lcm_url);
  ValidateTimeouts(r);
  ValidateRender(r, s.plan);

  s.render_enabled = Get<bool>(r.config["render"]["enabled"], path, "render.enabled");
  const YAML::Node processes = r.config["processes"];
  if (processes["renderer"] && processes["renderer"]["enabled"]) {
    s.render_enabled = Get<bool>(processes["renderer"]["enabled"], path, "processes.renderer.enabled");
  }
  AddProcesses(r, s, restart, experiment);
  if (Get<bool>(r.config["log"]["enabled"], path, "log.enabled")) {
    const std::vector<ProcessSpec> loggers = Loggers(r, experiment, restart);
    experiment.processes.insert(experiment.processes.begin(), loggers.begin(), loggers.end());
  }
  experiment.resolved = r.config;
  return experiment;
}

void WriteProcessConfigs(const Experiment& experiment) {
  for (const ProcessSpec& spec : experiment.processes) {
    if (spec.config_path.empty()) continue;
    std::filesystem::create_directories(std::filesystem::path(spec.config_path).parent_path());
    std::ofstream out(spec.config_path, std::ios::trunc);
    out << spec.config.dump(2) << '\n';
    if (!out) throw std::runtime_error("cannot write " + spec.config_path);
  }
}

}  // namespace ems::launcher
