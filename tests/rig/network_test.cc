// A policy on a host of its own behind an impaired link (issue 17, multi-host and a bad
// network): the launcher's relay delays, jitters, drops, duplicates and reorders every
// datagram between the rig and the slow policy. Needs ./ems test's network namespace.
#include <sched.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ems/sim_state_t.hpp"
#include "procs/node/channels.h"
#include "tests/rig/rig_test_util.h"

namespace ems::rig_test {
namespace {

namespace ch = procs::channels;

// SIM_STATE payload per tick (the first of each tick: later ones are re-publications).
std::map<int, std::vector<double>> StatesByTick(const std::string& run) {
  std::map<int, std::vector<double>> states;
  for (const sim_state_t& m : DecodeAll<sim_state_t>(ReadLog(run + "/log.lcm"), ch::kSimState)) {
    if (states.count(m.tick)) continue;
    std::vector<double> payload = m.qpos;
    payload.insert(payload.end(), m.qvel.begin(), m.qvel.end());
    states[m.tick] = payload;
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
  chunks_lost = stats["from_remote"]["ACTION_SLOW"]["lost"].get<long long>() +
                stats["to_remote"]["SWITCH_DECISION"]["lost"].get<long long>();
  EXPECT_GT(lost, 0);
  EXPECT_GT(duplicated, 0);
  // The runner heard the relay (it waited for its heartbeat) and the fuser's counters.
  const nlohmann::json& processes = b["processes"];
  ASSERT_TRUE(processes.contains("slow_policy_link")) << processes.dump();
  const std::string fuser = processes["fuser"].value("detail", "");
  if (chunks_lost > 0) EXPECT_GT(DetailCounter(fuser, "rerequests"), 0) << fuser;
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

// Two hosts on this machine: this test's own network namespace (the rig) and a second
// one (the "GPU host", ip netns add) joined to it by a veth pair, each end with its
// multicast route, so packets with TTL 1 cross the link once and go no further. The slow
// policy runs on the second host (hosts: {gpu: {netns: ...}}, processes.slow_policy.host:
// gpu, lcm_ttl: 1). Its process really sits in that namespace, and the episodes are those
// of the same run on one host, tick for tick.
TEST(Network, APolicyOnAnotherHostRunsTheSameEpisodes) {
  ASSERT_TRUE(InPrivateNetwork()) << "needs a private network namespace (./ems test)";
  // A namespace of this test process's own, so the link and routes below touch no other test.
  ASSERT_EQ(unshare(CLONE_NEWNET), 0) << "unshare(CLONE_NEWNET) needs root";
  const std::string host = "ems_gpu_" + std::to_string(getpid());
  const std::string in_host = "ip netns exec " + host + " ";
  struct RemoveHost {
    std::string name;
    ~RemoveHost() { Shell("ip netns del " + name + " 2>/dev/null"); }
  } remove_host{host};  // also when the set-up below fails half-way
  ASSERT_EQ(Shell("ip link set lo up && ip netns add " + host + " && " + in_host +
                  "ip link set lo up && "
                  "ip link add ems_rig0 type veth peer name ems_gpu0 netns " +
                  host +
                  " && "
                  "ip addr add 10.231.0.1/24 dev ems_rig0 && ip link set ems_rig0 up && "
                  "ip route add 224.0.0.0/4 dev ems_rig0 && " +
                  in_host + "ip addr add 10.231.0.2/24 dev ems_gpu0 && " + in_host + "ip link set ems_gpu0 up && " +
                  in_host + "ip route add 224.0.0.0/4 dev ems_gpu0"),
            0);
  const std::vector<std::string> common = {
      "--set", "tasks=[red_cube_on_plate]", "--set", "trials=2", "--set", "log.cameras=false",
      "--set", "render.enabled=false",      "--set", "lcm_ttl=1"};
  const std::string one = FreshRunDir("hosts_one"), two = FreshRunDir("hosts_two");
  ASSERT_EQ(Launch("expert/s2_only", common, one).exit_code, 0) << ReadFile(one + "/launch.out");
  std::vector<std::string> args = common;
  args.insert(args.end(), {"--set", "hosts={gpu: {netns: " + host + "}}", "--set", "processes.slow_policy.host=gpu"});
  const pid_t launcher = LaunchInBackground("expert/s2_only", args, two);
  // The slow policy's process, once it is up: in the second host's namespace.
  ino_t policy_namespace = 0;
  for (int i = 0; i < 400 && policy_namespace == 0; ++i) {
    for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
      const std::string pid = entry.path().filename().string();
      if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
      std::string command = ReadFile(entry.path().string() + "/cmdline");
      std::replace(command.begin(), command.end(), '\0', ' ');
      // The launcher's own child (other process sets may run on this machine).
      const std::string stat = ReadFile(entry.path().string() + "/stat");
      const size_t after_name = stat.rfind(')');
      if (after_name == std::string::npos) continue;
      const int parent = std::atoi(stat.c_str() + after_name + 4);  // ") S PPID"
      if (parent == launcher && command.find("ems_policy") != std::string::npos &&
          command.find("--slot slow") != std::string::npos) {
        policy_namespace = NamespaceInode(entry.path().string() + "/ns/net");
      }
    }
    usleep(25000);
  }
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(two + "/launch.out");
  EXPECT_EQ(policy_namespace, NamespaceInode("/var/run/netns/" + host));
  EXPECT_NE(policy_namespace, NamespaceInode("/proc/self/ns/net"));
  EXPECT_NE(ReadFile(two + "/commands.txt").find("slow_policy (network namespace " + host + "):"), std::string::npos);
  EXPECT_NE(ReadFile(two + "/config.yaml").find("ttl=1"), std::string::npos);
  const nlohmann::json a = nlohmann::json::parse(ReadFile(one + "/results.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadFile(two + "/results.json"));
  ASSERT_EQ(a["episodes"].size(), 2u);
  ASSERT_EQ(b["episodes"].size(), 2u);
  for (int e = 0; e < 2; ++e) {
    for (const char* field : {"success", "steps", "slow_calls", "n_slow_actions", "reason"}) {
      EXPECT_EQ(a["episodes"][e][field], b["episodes"][e][field]) << field << " of episode " << e;
    }
  }
  EXPECT_EQ(StatesByTick(one), StatesByTick(two));
}

}  // namespace
}  // namespace ems::rig_test
