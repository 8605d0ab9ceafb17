// Same results remote and local (issue 14): lockstep, the bundled System 2 served by
// `ems serve models/s2` and used through kind websocket (experiments/remote/
// s2_remote.yaml) gives exactly the actions of the in-process kind
// (experiments/fixed_switching.yaml) on the same seeds, System 1 local in both. Runs in
// ./ems test's private network namespace (LCM); the server is on its loopback.
#include <chrono>
#include <map>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/process_status_t.hpp"
#include "procs/runtime/launcher/listening_child.h"
#include "procs/runtime/node/channels.h"
#include "tests/rig/rig_test_util.h"

namespace ems::rig_test {
namespace {

namespace ch = procs::channels;

// Each episode's first chunk per decision (re-sent answers dropped), episodes in log order.
std::vector<std::vector<action_chunk_t>> ChunksByEpisode(const std::vector<LoggedEvent>& log,
                                                         const std::string& channel) {
  std::vector<std::vector<action_chunk_t>> episodes;
  std::map<int64_t, size_t> index_of_episode;
  std::map<std::pair<int64_t, int64_t>, bool> seen;
  for (const action_chunk_t& chunk : DecodeAll<action_chunk_t>(log, channel)) {
    if (!seen.emplace(std::make_pair(chunk.episode_id, chunk.decision_id), true).second) continue;
    if (!index_of_episode.count(chunk.episode_id)) {
      index_of_episode[chunk.episode_id] = episodes.size();
      episodes.emplace_back();
    }
    episodes[index_of_episode[chunk.episode_id]].push_back(chunk);
  }
  return episodes;
}

// Every executed command (tick, source, action), episodes in log order.
std::vector<std::vector<std::vector<float>>> CommandsByEpisode(const std::vector<LoggedEvent>& log) {
  std::vector<std::vector<std::vector<float>>> episodes;
  int64_t episode = -1;
  for (const arm_command_t& command : DecodeAll<arm_command_t>(log, ch::kArmCommand)) {
    if (command.episode_id != episode) {
      episode = command.episode_id;
      episodes.emplace_back();
    }
    std::vector<float> row = {static_cast<float>(command.tick), static_cast<float>(command.source)};
    row.insert(row.end(), command.action.begin(), command.action.end());
    episodes.back().push_back(row);
  }
  return episodes;
}

TEST(RemotePolicy, ServedSystem2GivesTheSameActionsAsInProcessOnTheSameSeeds) {
  ASSERT_TRUE(InPrivateNetwork()) << "multi-process LCM tests must run in a private network namespace (./ems test)";
  launcher::ListeningChild server({BinDir() + "/ems_serve", EMS_SOURCE_DIR "/models/s2", "--port", "0"}, 60.0);
  const std::vector<std::string> episodes = {"--set", "tasks=[blue_cube_in_bowl, bottle_on_plate]", "--set",
                                             "trials=1"};
  std::vector<std::string> remote_args = episodes;
  remote_args.insert(remote_args.end(),
                     {"--set", "slow_policy.websocket.url=ws://127.0.0.1:" + std::to_string(server.port())});
  const std::string remote_run = FreshRunDir("remote_s2"), local_run = FreshRunDir("local_s2");
  const LaunchResult remote = Launch("remote/s2_remote", remote_args, remote_run);
  ASSERT_EQ(remote.exit_code, 0) << remote.output;
  const LaunchResult local = Launch("fixed_switching", episodes, local_run);
  ASSERT_EQ(local.exit_code, 0) << local.output;

  const std::vector<LoggedEvent> remote_log = ReadLog(remote_run + "/log.lcm");
  const std::vector<LoggedEvent> local_log = ReadLog(local_run + "/log.lcm");
  const auto remote_slow = ChunksByEpisode(remote_log, ch::kActionSlow);
  const auto local_slow = ChunksByEpisode(local_log, ch::kActionSlow);
  ASSERT_EQ(remote_slow.size(), 2u);
  ASSERT_EQ(local_slow.size(), 2u);
  int identical_chunks = 0;
  for (size_t e = 0; e < 2; ++e) {
    ASSERT_EQ(remote_slow[e].size(), local_slow[e].size()) << "episode " << e;
    ASSERT_FALSE(remote_slow[e].empty());
    for (size_t k = 0; k < remote_slow[e].size(); ++k) {
      const action_chunk_t& r = remote_slow[e][k];
      const action_chunk_t& l = local_slow[e][k];
      EXPECT_EQ(r.model.rfind("websocket ws://127.0.0.1:", 0), 0u) << r.model;
      EXPECT_EQ(r.observation_tick, l.observation_tick);
      EXPECT_EQ(r.num_executable, l.num_executable);
      EXPECT_EQ(r.actions, l.actions) << "episode " << e << ", slow chunk " << k;
      EXPECT_GT(r.inference_us, 0);  // network + server, logged like any inference
      identical_chunks += r.actions == l.actions;
    }
  }
  // Hence every executed command, System 1's and the fused ones too, and the outcomes.
  EXPECT_EQ(CommandsByEpisode(remote_log), CommandsByEpisode(local_log));
  const nlohmann::json remote_results = nlohmann::json::parse(ReadFile(remote_run + "/results.json"));
  const nlohmann::json local_results = nlohmann::json::parse(ReadFile(local_run + "/results.json"));
  for (size_t e = 0; e < 2; ++e) {
    const nlohmann::json& r = remote_results.at("episodes").at(e);
    const nlohmann::json& l = local_results.at("episodes").at(e);
    EXPECT_EQ(r.at("success"), l.at("success"));
    EXPECT_EQ(r.at("steps"), l.at("steps"));
    EXPECT_EQ(r.at("seed"), l.at("seed"));
  }
  std::printf("identical slow chunks: %d of %zu + %zu; successes remote %s / %s, local %s / %s\n", identical_chunks,
              remote_slow[0].size(), remote_slow[1].size(), remote_results["episodes"][0]["success"].dump().c_str(),
              remote_results["episodes"][1]["success"].dump().c_str(),
              local_results["episodes"][0]["success"].dump().c_str(),
              local_results["episodes"][1]["success"].dump().c_str());
}

// A policy server that is not there when the rig starts: the slow policy's calls fail,
// counted, and are re-requested by the fuser; once the server is up the next re-request
// connects and the episode finishes with System 2's chunks.
TEST(RemotePolicy, RigRunsOnWhileTheServerIsDownAndUsesItOnceItIsUp) {
  ASSERT_TRUE(InPrivateNetwork()) << "multi-process LCM tests must run in a private network namespace (./ems test)";
  int port = 0;
  {
    launcher::ListeningChild probe({BinDir() + "/ems_serve", "expert", "--port", "0"}, 30.0);
    port = probe.port();  // free again once the probe stops
  }
  const std::string run = FreshRunDir("remote_down");
  const pid_t launcher = LaunchInBackground(
      "remote/s2_remote",
      {"--set", "tasks=[blue_cube_in_bowl]", "--set", "trials=1", "--set",
       "slow_policy.websocket.url=ws://127.0.0.1:" + std::to_string(port), "--set",
       "slow_policy.websocket.reconnect_initial_s=0.05", "--set", "slow_policy.websocket.reconnect_max_s=0.1", "--set",
       // The first decision stays open (re-requested every 0.2 s, no HOLD) until the server
       // answers, however long its start takes; with the default hold_after the arm would
       // hold every tick and the episode end as a fault, which is the fuser's tested path.
       "timeouts.rerequest_s=0.2", "--set", "timeouts.hold_after=100000", "--set", "timeouts.stall_s=300"},
      run);
  // Start the server only once the slow policy has reported a failed call.
  bool failed_first = false;
  for (int waited = 0; waited < 600 && !failed_first; ++waited) {
    failed_first = ReadFile(run + "/slow_policy.stderr").find("inference failed") != std::string::npos;
    if (!failed_first) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(failed_first) << ReadFile(run + "/slow_policy.stderr");
  launcher::ListeningChild server(
      {BinDir() + "/ems_serve", EMS_SOURCE_DIR "/models/s2", "--port", std::to_string(port)}, 60.0);
  ASSERT_EQ(WaitLauncher(launcher, 240), 0) << ReadFile(run + "/launch.out");
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  const nlohmann::json results = nlohmann::json::parse(ReadFile(run + "/results.json"));
  ASSERT_EQ(results.at("episodes").size(), 1u);
  EXPECT_GT(results["episodes"][0].at("steps").get<int>(), 0);
  const auto slow = ChunksByEpisode(log, ch::kActionSlow);
  ASSERT_EQ(slow.size(), 1u);
  EXPECT_FALSE(slow[0].empty());  // System 2 answered once the server was up
  std::string detail;
  for (const process_status_t& status : DecodeAll<process_status_t>(log, ch::kProcessStatus)) {
    if (status.name == "slow_policy") detail = status.detail;
  }
  std::printf("slow_policy status: %s; episode: %s\n", detail.c_str(), results["episodes"][0].dump().c_str());
  EXPECT_EQ(detail.find("inference_errors=0"), std::string::npos) << detail;
  EXPECT_NE(detail.find(" connect="), std::string::npos) << detail;  // the refused connects, counted
  EXPECT_NE(detail.find(" connects=1"), std::string::npos) << detail;
}

// A policy server that never comes up: each episode's slow calls fail (counted), the
// fuser holds the arm after its re-requests, the runner ends the episode as a fault,
// and the run goes on to the next episode and ends normally.
TEST(RemotePolicy, ADeadServerMarksEachEpisodeAFaultAndTheRunGoesOn) {
  ASSERT_TRUE(InPrivateNetwork()) << "multi-process LCM tests must run in a private network namespace (./ems test)";
  int port = 0;
  {
    launcher::ListeningChild probe({BinDir() + "/ems_serve", "expert", "--port", "0"}, 30.0);
    port = probe.port();  // nothing listens there once the probe stops
  }
  const std::string run = FreshRunDir("remote_dead");
  const LaunchResult result =
      Launch("remote/s2_remote",
             {"--set", "tasks=[blue_cube_in_bowl, bottle_on_plate]", "--set", "trials=1", "--set",
              "switcher.kind=always-slow", "--set", "slow_policy.websocket.url=ws://127.0.0.1:" + std::to_string(port),
              "--set", "slow_policy.websocket.reconnect_initial_s=0.05", "--set",
              // 20 re-requests 0.05 s apart before the fuser holds: a second of failing calls.
              "slow_policy.websocket.reconnect_max_s=0.1", "--set", "timeouts.rerequest_s=0.05", "--set",
              "timeouts.hold_after=20"},
             run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json results = nlohmann::json::parse(ReadFile(run + "/results.json"));
  ASSERT_EQ(results.at("episodes").size(), 2u);
  for (const nlohmann::json& episode : results["episodes"]) {
    EXPECT_FALSE(episode.at("success").get<bool>()) << episode.dump();
    EXPECT_EQ(episode.at("reason"), "fault") << episode.dump();
  }
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  EXPECT_TRUE(DecodeAll<action_chunk_t>(log, ch::kActionSlow).empty());  // no chunk was ever answered
  std::string detail;
  for (const process_status_t& status : DecodeAll<process_status_t>(log, ch::kProcessStatus)) {
    if (status.name == "slow_policy") detail = status.detail;
  }
  EXPECT_NE(detail.find("inference_errors="), std::string::npos) << detail;
  EXPECT_EQ(detail.find("inference_errors=0 "), std::string::npos) << detail;
  EXPECT_NE(detail.find(" connects=0"), std::string::npos) << detail;
}

}  // namespace
}  // namespace ems::rig_test
