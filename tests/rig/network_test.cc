// A policy on a host of its own behind an impaired link (issue 17, multi-host and a bad
// network): the launcher's relay delays, jitters, drops, duplicates and reorders every
// datagram between the rig and the slow policy. Needs ./ems test's network namespace.
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <utility>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lcmtypes/channels.h"
#include "ems/sim_state_t.hpp"
#include "procs/runtime/node/channels.h"
#include "tests/rig/rig_test_util.h"
#include "tests/test_temp.h"

namespace ems::rig_test {
namespace {

namespace ch = procs::channels;

// SIM_STATE payload per episode and tick (the first of each: later ones are re-publications);
// a state the log lost shows as its (episode, tick) missing.
std::map<std::pair<int64_t, int>, std::vector<double>> StatesByTick(const std::string& run) {
  std::map<std::pair<int64_t, int>, std::vector<double>> states;
  for (const sim_state_t& m : DecodeAll<sim_state_t>(ReadLog(run + "/log.lcm"), ch::kSimState)) {
    const std::pair<int64_t, int> key(m.episode_id, m.tick);
    if (states.count(key)) continue;  // re-published after a wait: the same state
    std::vector<double> payload = m.qpos;
    payload.insert(payload.end(), m.qvel.begin(), m.qvel.end());
    states[key] = payload;
  }
  return states;
}

long long DetailCounter(const std::string& detail, const std::string& key) {
  const size_t at = detail.find(key + "=");
  return at == std::string::npos ? -1 : std::stoll(detail.substr(at + key.size() + 1));
}

// Lockstep: the world waits for every command, so a bad link costs wall time only. With
// 50 +- 10 ms each way, 20 % loss, 5 % duplicates and 5 % reordering to and from the slow
// policy, every episode ends as on a clean link, tick for tick; the lost datagrams are
// recovered by the fuser's re-requests and the sim's re-publications, and the duplicated
// and late chunks are counted by the fuser, never executed twice.
TEST(Network, ImpairedLinkToTheSlowPolicyCostsTimeNotResults) {
  ASSERT_TRUE(InPrivateNetwork()) << "needs a private network namespace (./ems test)";
  const std::vector<std::string> common = {"--set", "tasks=[red_cube_on_plate]", "--set", "trials=2",
                                           "--set", "log.cameras=false",         "--set", "timeouts.rerequest_s=0.3",
                                           "--set", "timeouts.republish_s=0.3"};
  const std::string clean = FreshRunDir("network_clean"), impaired = FreshRunDir("network_impaired");
  ASSERT_EQ(Launch("expert/s2_only", common, clean).exit_code, 0) << ReadFile(clean + "/launch.out");
  std::vector<std::string> args = common;
  args.insert(args.end(), {"--set",
                           "processes.slow_policy.network={delay_ms: 50, jitter_ms: 10, loss: 0.2, "
                           "duplicate: 0.05, reorder: 0.05, seed: 3}"});
  const LaunchResult run = Launch("expert/s2_only", args, impaired);
  ASSERT_EQ(run.exit_code, 0) << run.output;

  const nlohmann::json a = nlohmann::json::parse(ReadFile(clean + "/results.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadFile(impaired + "/results.json"));
  ASSERT_EQ(a["episodes"].size(), 2u);
  ASSERT_EQ(b["episodes"].size(), 2u);
  for (int e = 0; e < 2; ++e) {
    EXPECT_TRUE(b["episodes"][e]["success"].get<bool>()) << b["episodes"][e].dump();
    EXPECT_EQ(b["episodes"][e]["steps"], a["episodes"][e]["steps"]);
    EXPECT_EQ(b["episodes"][e]["slow_calls"], a["episodes"][e]["slow_calls"]);
  }
  EXPECT_EQ(StatesByTick(impaired), StatesByTick(clean));

  // The relay's own account: datagrams lost and duplicated both ways.
  const nlohmann::json stats = nlohmann::json::parse(ReadFile(impaired + "/slow_policy_link.json"));
  long long lost = 0, duplicated = 0, chunks_lost = 0;
  for (const char* link : {"to_remote", "from_remote"}) {
    ASSERT_TRUE(stats.contains(link)) << stats.dump();
    for (const auto& [channel, c] : stats[link].items()) {
      lost += c["lost"].get<long long>();
      duplicated += c["duplicated"].get<long long>();
      // Every copy that got through was delivered, or was still on its way at the end.
      EXPECT_EQ(c["delivered"].get<long long>() + c["in_flight"].get<long long>(),
                c["received"].get<long long>() - c["lost"].get<long long>() + c["duplicated"].get<long long>())
          << link << " " << channel;
      EXPECT_LE(c["in_flight"].get<long long>(), 5) << link << " " << channel;
    }
  }
  chunks_lost = stats["from_remote"][ems::channels::kActionSlow]["lost"].get<long long>() +
                stats["to_remote"][ems::channels::kSwitchDecision]["lost"].get<long long>();
  EXPECT_GT(lost, 0);
  EXPECT_GT(duplicated, 0);
  // The runner heard the relay (it waited for its heartbeat) and the fuser's counters.
  const nlohmann::json& processes = b["processes"];
  ASSERT_TRUE(processes.contains("slow_policy_link")) << processes.dump();
  const std::string fuser = processes["fuser"].value("detail", "");
  if (chunks_lost > 0) {
    EXPECT_GT(DetailCounter(fuser, "rerequests"), 0) << fuser;
  }
  EXPECT_GE(DetailCounter(fuser, "late_chunks"), 0) << fuser;
  std::printf("impaired link: %lld datagrams lost, %lld duplicated (%lld decisions or chunks lost); fuser %s\n", lost,
              duplicated, chunks_lost, fuser.c_str());
}

// Runs a shell command; its exit status.
int Shell(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The inode of a network namespace file (/proc/PID/ns/net, /var/run/netns/NAME).
ino_t NamespaceInode(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 ? info.st_ino : 0;
}

// A second host on this machine: a network namespace (ip netns add) joined to this test
// process's own one (made with unshare, so the link and routes touch no other test) by a
// veth pair, each end with its multicast route, so packets with TTL 1 cross the link once
// and go no further. The rig's end is 10.231.0.1, the host's 10.231.0.2. Removed (with an
// sshd started in it) when it goes out of scope.
class SecondHost {
 public:
  SecondHost() : name_("ems_gpu_" + std::to_string(getpid())) {}
  ~SecondHost() {
    if (!sshd_pid_file_.empty()) Shell("kill $(cat " + sshd_pid_file_ + ") 2>/dev/null");
    Shell("ip netns del " + name_ + " 2>/dev/null");
  }
  // Fails the test when the namespaces cannot be made.
  void Create() {
    ASSERT_EQ(unshare(CLONE_NEWNET), 0) << "unshare(CLONE_NEWNET) needs root";
    const std::string in_host = In();
    ASSERT_EQ(Shell("ip link set lo up && ip netns add " + name_ + " && " + in_host + "ip link set lo up && " +
                    "ip link add ems_rig0 type veth peer name ems_gpu0 netns " + name_ + " && " +
                    "ip addr add 10.231.0.1/24 dev ems_rig0 && ip link set ems_rig0 up && "
                    "ip route add 224.0.0.0/4 dev ems_rig0 && " +
                    in_host + "ip addr add 10.231.0.2/24 dev ems_gpu0 && " + in_host + "ip link set ems_gpu0 up && " +
                    in_host + "ip route add 224.0.0.0/4 dev ems_gpu0"),
              0);
  }
  // An sshd of its own in the host (port 2222, keys made here, root by key only); the ssh
  // options that reach it are returned.
  std::vector<std::string> StartSshd(const std::string& dir) {
    std::filesystem::create_directories(dir);
    const std::string config = dir + "/sshd_config";
    std::ofstream(config) << "ListenAddress 10.231.0.2:2222\nHostKey " << dir << "/host_key\nAuthorizedKeysFile " << dir
                          << "/authorized_keys\nPidFile " << dir
                          << "/sshd.pid\nPermitRootLogin prohibit-password\nPasswordAuthentication no\n"
                             "KbdInteractiveAuthentication no\nUsePAM no\nStrictModes no\nPrintMotd no\n";
    EXPECT_EQ(
        Shell("ssh-keygen -q -t ed25519 -N '' -f " + dir + "/host_key && ssh-keygen -q -t ed25519 -N '' -f " + dir +
              "/client_key && cp " + dir + "/client_key.pub " + dir + "/authorized_keys && mkdir -p /run/sshd && " +
              In() + "/usr/sbin/sshd -f " + config + " -E " + dir + "/sshd.log"),
        0)
        << ReadFile(dir + "/sshd.log");
    sshd_pid_file_ = dir + "/sshd.pid";
    return {"-p", "2222",
            "-i", dir + "/client_key",
            "-o", "StrictHostKeyChecking=no",
            "-o", "UserKnownHostsFile=/dev/null",
            "-o", "LogLevel=ERROR"};
  }
  const std::string& name() const { return name_; }
  std::string In() const { return "ip netns exec " + name_ + " "; }
  ino_t Namespace() const { return NamespaceInode("/var/run/netns/" + name_); }

 private:
  std::string name_;
  std::string sshd_pid_file_;
};

// A process's command line (spaces for its NULs) and its parent's pid.
struct ProcessInfo {
  pid_t pid = 0, parent = 0;
  std::string command;
  ino_t net_namespace = 0;
};
std::vector<ProcessInfo> Processes() {
  std::vector<ProcessInfo> found;
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = entry.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    ProcessInfo info;
    info.pid = std::atoi(pid.c_str());
    info.command = ReadFile(entry.path().string() + "/cmdline");
    std::replace(info.command.begin(), info.command.end(), '\0', ' ');
    const std::string stat = ReadFile(entry.path().string() + "/stat");
    const size_t after_name = stat.rfind(')');
    if (after_name == std::string::npos) continue;
    info.parent = std::atoi(stat.c_str() + after_name + 4);  // ") S PPID"
    info.net_namespace = NamespaceInode(entry.path().string() + "/ns/net");
    found.push_back(info);
  }
  return found;
}

// The slow policy's process in a network namespace: its pid, or 0.
pid_t SlowPolicyIn(ino_t net_namespace) {
  for (const ProcessInfo& p : Processes()) {
    if (p.net_namespace == net_namespace && p.command.rfind("/ems_policy") != std::string::npos &&
        p.command.find("--name slow_policy") != std::string::npos && p.command.find("bash") != 0) {
      return p.pid;
    }
  }
  return 0;
}

const std::vector<std::string> kTwoEpisodes = {
    "--set", "tasks=[red_cube_on_plate]", "--set", "trials=2", "--set", "log.cameras=false",
    "--set", "render.enabled=false",      "--set", "lcm_ttl=1"};

void ExpectSameEpisodes(const std::string& one, const std::string& two) {
  const nlohmann::json a = nlohmann::json::parse(ReadFile(one + "/results.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadFile(two + "/results.json"));
  ASSERT_EQ(a["episodes"].size(), 2u);
  ASSERT_EQ(b["episodes"].size(), 2u);
  for (int e = 0; e < 2; ++e) {
    for (const char* field : {"success", "steps", "slow_calls", "n_slow_actions", "reason"}) {
      EXPECT_EQ(a["episodes"][e][field], b["episodes"][e][field]) << field << " of episode " << e;
    }
  }
  const auto states = StatesByTick(one);
  EXPECT_EQ(states.size(), a["episodes"][0]["steps"].get<size_t>() + a["episodes"][1]["steps"].get<size_t>() + 2)
      << "one state per tick of each episode, its reset (tick 0) included";
  EXPECT_EQ(states, StatesByTick(two));
}

// The slow policy on a host of its own (hosts: {gpu: {netns: ...}}, processes.slow_policy.host:
// gpu, lcm_ttl: 1): its process really sits in that namespace, and the episodes are
// those of the same run on one host, tick for tick.
TEST(Network, APolicyOnAnotherHostRunsTheSameEpisodes) {
  ASSERT_TRUE(InPrivateNetwork()) << "needs a private network namespace (./ems test)";
  SecondHost host;
  ASSERT_NO_FATAL_FAILURE(host.Create());
  const std::string one = FreshRunDir("hosts_one"), two = FreshRunDir("hosts_two");
  ASSERT_EQ(Launch("expert/s2_only", kTwoEpisodes, one).exit_code, 0) << ReadFile(one + "/launch.out");
  std::vector<std::string> args = kTwoEpisodes;
  args.insert(args.end(),
              {"--set", "hosts={gpu: {netns: " + host.name() + "}}", "--set", "processes.slow_policy.host=gpu"});
  const pid_t launcher = LaunchInBackground("expert/s2_only", args, two);
  // The slow policy's process, once it is up: the launcher's own child (other process
  // sets may run on this machine), in the second host's namespace.
  ino_t policy_namespace = 0;
  for (int i = 0; i < 400 && policy_namespace == 0; ++i) {
    for (const ProcessInfo& p : Processes()) {
      if (p.parent == launcher && p.command.find("ems_policy") != std::string::npos &&
          p.command.find("--name slow_policy") != std::string::npos) {
        policy_namespace = p.net_namespace;
      }
    }
    usleep(25000);
  }
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(two + "/launch.out");
  EXPECT_EQ(policy_namespace, host.Namespace());
  EXPECT_NE(policy_namespace, NamespaceInode("/proc/self/ns/net"));
  EXPECT_NE(ReadFile(two + "/commands.txt").find("slow_policy (network namespace " + host.name() + "):"),
            std::string::npos);
  EXPECT_NE(ReadFile(two + "/config.yaml").find("ttl=1"), std::string::npos);
  ExpectSameEpisodes(one, two);
}

// The slow policy on a machine reached over ssh (hosts: {gpu: {ssh: root@10.231.0.2,
// ssh_options: [...]}}): a real sshd in the second host's namespace runs it. The
// episodes are those of the same run on one host, tick for tick. The remote process
// lives exactly as long as its connection: killing the launcher's ssh child ends it
// (the lifeline, SshArgv) and the supervisor's respawn starts a new one; killing the
// remote process is a crash the launcher sees (ssh exits 137) and respawns; and once the
// run is over nothing of it is left on the host.
TEST(Network, APolicyOverSshRunsTheSameEpisodesAndEndsWithItsConnection) {
  ASSERT_TRUE(InPrivateNetwork()) << "needs a private network namespace (./ems test)";
  ASSERT_TRUE(std::filesystem::exists("/usr/sbin/sshd")) << "needs openssh-server (./ems test installs it)";
  SecondHost host;
  ASSERT_NO_FATAL_FAILURE(host.Create());
  const std::vector<std::string> ssh_options = host.StartSshd(ems::testing::TempPath("ssh_host"));
  std::string options;
  for (const std::string& option : ssh_options) options += (options.empty() ? "" : ", ") + option;
  std::vector<std::string> args = kTwoEpisodes;
  args.insert(args.end(), {"--set", "hosts={gpu: {ssh: root@10.231.0.2, ssh_options: [" + options + "]}}", "--set",
                           "processes.slow_policy.host=gpu"});
  const std::string one = FreshRunDir("ssh_one"), two = FreshRunDir("ssh_two"), three = FreshRunDir("ssh_three");
  ASSERT_EQ(Launch("expert/s2_only", kTwoEpisodes, one).exit_code, 0) << ReadFile(one + "/launch.out");

  // A clean run: the policy is sshd's, in the host's namespace; nothing left after.
  const pid_t launcher = LaunchInBackground("expert/s2_only", args, two);
  pid_t remote = 0;
  for (int i = 0; i < 400 && remote == 0; ++i, usleep(25000)) remote = SlowPolicyIn(host.Namespace());
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(two + "/launch.out") << ReadFile(two + "/slow_policy.stderr");
  EXPECT_NE(remote, 0) << "no slow policy ran in the host's namespace";
  EXPECT_NE(ReadFile(two + "/commands.txt").find("slow_policy (ssh root@10.231.0.2): "), std::string::npos);
  ExpectSameEpisodes(one, two);
  usleep(500000);
  EXPECT_EQ(SlowPolicyIn(host.Namespace()), 0) << "the remote policy outlived its run";

  // The local ssh killed: the remote process goes with it, and a new one takes over.
  std::vector<std::string> slow_args = args;
  slow_args.insert(slow_args.end(), {"--set", "trials=20"});
  const pid_t killed_run = LaunchInBackground("expert/s2_only", slow_args, three);
  pid_t first = 0, ssh_client = 0;
  for (int i = 0; i < 400 && (first == 0 || ssh_client == 0); ++i, usleep(25000)) {
    first = SlowPolicyIn(host.Namespace());
    for (const ProcessInfo& p : Processes()) {
      if (p.parent == killed_run && p.command.rfind("ssh ", 0) == 0 &&
          p.command.find("--name slow_policy") != std::string::npos) {
        ssh_client = p.pid;
      }
    }
  }
  ASSERT_NE(first, 0);
  ASSERT_NE(ssh_client, 0);
  usleep(300000);
  ASSERT_EQ(kill(ssh_client, SIGKILL), 0);
  bool first_gone = false;
  for (int i = 0; i < 200 && !first_gone; ++i, usleep(25000)) first_gone = kill(first, 0) != 0;
  EXPECT_TRUE(first_gone) << "the remote policy outlived its ssh connection by 5 s";
  pid_t second = 0;
  for (int i = 0; i < 400 && (second == 0 || second == first); ++i, usleep(25000))
    second = SlowPolicyIn(host.Namespace());
  ASSERT_NE(second, 0) << "no respawned policy on the host";
  ASSERT_EQ(kill(second, SIGKILL), 0);  // and a crash of the remote process itself
  ASSERT_EQ(WaitLauncher(killed_run, 180), 0) << ReadFile(three + "/launch.out");
  const std::string events = ReadFile(three + "/events.txt");
  EXPECT_NE(events.find("slow_policy: exit 137"), std::string::npos) << events;
  size_t respawns = 0;
  for (size_t at = events.find("slow_policy: respawned"); at != std::string::npos;
       at = events.find("slow_policy: respawned", at + 1)) {
    ++respawns;
  }
  EXPECT_EQ(respawns, 2u) << events;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(three + "/results.json"))["episodes"].size(), 20u);
  usleep(500000);
  EXPECT_EQ(SlowPolicyIn(host.Namespace()), 0) << "the remote policy outlived its run";
}

}  // namespace
}  // namespace ems::rig_test
