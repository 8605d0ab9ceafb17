// Multi-process tests of the LCM process set, run through the real launcher. They
// require a private network namespace (./ems test provides one).
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/arm_joints_t.hpp"
#include "ems/boundary_t.hpp"
#include "ems/camera_frame_t.hpp"
#include "ems/driver_status_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/joint_command_t.hpp"
#include "ems/process_status_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "logger/lcm_log_reader.h"
#include "procs/runtime/node/channels.h"
#include "tests/rig/rig_test_util.h"

namespace ems::rig_test {
namespace {

namespace ch = procs::channels;
// Copies of the generated constants (their in-class declarations have no definition to bind references to).
constexpr int8_t kSlow = arm_command_t::SOURCE_SLOW;
constexpr int8_t kFast = arm_command_t::SOURCE_FAST;
constexpr int8_t kFused = arm_command_t::SOURCE_FUSED;
constexpr int8_t kChunkSlow = action_chunk_t::SOURCE_SLOW;
constexpr int8_t kChunkFast = action_chunk_t::SOURCE_FAST;

class ProcessSet : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(InPrivateNetwork()) << "multi-process LCM tests must run in a private network namespace "
                                       "(use ./ems test); refusing to send multicast on this network";
  }
};

nlohmann::json Results(const std::string& run_dir) {
  return nlohmann::json::parse(ReadFile(run_dir + "/results.json"));
}

// Ticks of ARM_COMMAND per episode, with the source of each.
// Every ARM_COMMAND of each episode's ticks, in log order.
std::map<int64_t, std::map<int, std::vector<arm_command_t>>> CommandsByEpisode(const std::vector<LoggedEvent>& log) {
  std::map<int64_t, std::map<int, std::vector<arm_command_t>>> commands;
  for (const arm_command_t& m : DecodeAll<arm_command_t>(log, ch::kArmCommand)) {
    commands[m.episode_id][m.tick].push_back(m);
  }
  return commands;
}

std::map<int64_t, episode_t> EpisodeEnds(const std::vector<LoggedEvent>& log) {
  std::map<int64_t, episode_t> ends;
  for (const episode_t& m : DecodeAll<episode_t>(log, ch::kEpisode)) {
    if (m.event == episode_t::EVENT_END) ends[m.episode_id] = m;
  }
  return ends;
}

// Every channel of the rig is in the log, whichever buses it travelled on.
void ExpectEveryChannel(const std::vector<LoggedEvent>& log) {
  std::set<std::string> channels;
  for (const LoggedEvent& event : log) channels.insert(event.channel);
  for (const char* channel : {ch::kSimState, ch::kArmJoints, ch::kEpisode, ch::kEpisodeControl, ch::kTask, ch::kCameras,
                              ch::kRobotState, ch::kBoundary, ch::kSwitchDecision, ch::kActionSlow, ch::kActionFast,
                              ch::kArmCommand, ch::kJointCommand, ch::kDriverStatus, ch::kProcessStatus}) {
    EXPECT_TRUE(channels.count(channel)) << channel << " is not in the log";
  }
}

// Every channel is in the log; CAMERAS travels on its own bus (issue 19), recorded by its
// own stock lcm-logger, and lockstep with rendering gives every published state its images.
void ExpectEveryChannelAndEveryStateImaged(const std::string& run, const std::vector<LoggedEvent>& log) {
  ExpectEveryChannel(log);
  std::set<std::string> main_channels, camera_bus_channels;
  for (const LoggedEvent& event : ReadLog(run + "/log.CAMERAS.lcm")) camera_bus_channels.insert(event.channel);
  {
    logger::LcmLogReader main_only(run + "/log.lcm");
    EXPECT_EQ(main_only.files().size(), 2u);
  }
  std::filesystem::copy_file(run + "/log.lcm", run + "/main_only.lcm");
  for (const LoggedEvent& event : ReadLog(run + "/main_only.lcm")) main_channels.insert(event.channel);
  camera_bus_channels.erase("LCM_SELF_TEST");  // every subscriber's start-up check, logged too
  EXPECT_EQ(camera_bus_channels, (std::set<std::string>{ch::kCameras}));
  EXPECT_FALSE(main_channels.count(ch::kCameras));
  EXPECT_TRUE(main_channels.count(ch::kSimState));
  std::set<std::pair<int64_t, int>> imaged;
  for (const camera_frame_t& m : DecodeAll<camera_frame_t>(log, ch::kCameras)) {
    EXPECT_EQ(m.num_views, 2);
    EXPECT_EQ(m.images[0].width, 128);
    imaged.insert({m.episode_id, m.tick});
  }
  for (const sim_state_t& m : DecodeAll<sim_state_t>(log, ch::kSimState)) {
    EXPECT_TRUE(imaged.count({m.episode_id, m.tick}))
        << "no CAMERAS for episode " << m.episode_id << " tick " << m.tick;
  }
}

// One command per tick 0 .. steps-1 (on a loaded machine the sim may re-publish a tick's
// state before the command reaches it, and the fuser then resends that same command: a
// tick may carry copies, never two different commands), counted as results.json counts
// them, and a handoff never goes straight from one system to the other.
void ExpectOneCommandPerTickAndFusedHandoffs(const nlohmann::json& record, const episode_t& end,
                                             const std::map<int, std::vector<arm_command_t>>& ticks) {
  const int64_t episode = end.episode_id;
  ASSERT_EQ(static_cast<int>(ticks.size()), end.steps);
  long long slow = 0, fast = 0, fused = 0;
  int8_t previous = -1;
  int handoffs = 0;
  for (int tick = 0; tick < end.steps; ++tick) {
    ASSERT_EQ(ticks.count(tick), 1u) << "episode " << episode << " tick " << tick << " has no command";
    const std::vector<arm_command_t>& copies = ticks.at(tick);
    for (const arm_command_t& copy : copies) {
      ASSERT_TRUE(copy.source == copies[0].source && copy.action == copies[0].action &&
                  copy.decision_id == copies[0].decision_id)
          << "episode " << episode << " tick " << tick << " was given two different commands";
    }
    const int8_t source = copies[0].source;
    slow += source == kSlow;
    fast += source == kFast;
    fused += source == kFused;
    // A fused action sits between the two systems.
    if (previous == kSlow) {
      EXPECT_NE(source, kFast) << "tick " << tick;
    }
    if (previous == kFast) {
      EXPECT_NE(source, kSlow) << "tick " << tick;
    }
    handoffs += source == kFused;
    previous = source;
  }
  EXPECT_EQ(record["n_slow_actions"].get<long long>(), slow);
  EXPECT_EQ(record["n_fast_actions"].get<long long>(), fast);
  EXPECT_EQ(record["n_fused_actions"].get<long long>(), fused);
  EXPECT_GE(handoffs, 2) << "the every-4 schedule hands off both ways in a 40-step episode";
}

// Each fused action's motion is the mean of the two chunk actions it came from; its
// gripper is the incoming system's (slow for fast -> slow, fast for slow -> fast).
void ExpectFusedActionsAreTheMeanOfTheirChunks(const std::vector<LoggedEvent>& log) {
  std::map<std::pair<int64_t, int64_t>, std::map<int8_t, action_chunk_t>> chunks;
  for (const char* channel : {ch::kActionSlow, ch::kActionFast}) {
    for (const action_chunk_t& m : DecodeAll<action_chunk_t>(log, channel)) {
      chunks[{m.episode_id, m.decision_id}][m.source] = m;
    }
  }
  int checked = 0;
  int64_t last_slow_decision = 0, last_episode = 0;
  for (const arm_command_t& m : DecodeAll<arm_command_t>(log, ch::kArmCommand)) {
    if (m.episode_id != last_episode) {
      last_slow_decision = 0;
      last_episode = m.episode_id;
    }
    const auto& here = chunks[{m.episode_id, m.decision_id}];
    if (m.source == kFused) {
      const bool fast_to_slow = here.count(kChunkSlow) > 0;
      const std::vector<float>& slow_action =
          fast_to_slow ? here.at(kChunkSlow).actions[0]
                       : chunks[{m.episode_id, last_slow_decision}].at(kChunkSlow).actions[5];
      const std::vector<float>& fast_action = here.at(kChunkFast).actions[0];
      for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(m.action[i], 0.5f * (slow_action[i] + fast_action[i]));
      EXPECT_FLOAT_EQ(m.action[6], fast_to_slow ? slow_action[6] : fast_action[6]);
      ++checked;
    }
    if (here.count(kChunkSlow)) last_slow_decision = m.decision_id;
  }
  EXPECT_GE(checked, 4);
}

TEST_F(ProcessSet, LockstepRunIsCompleteConsistentAndFusesAtEveryHandoff) {
  const std::string run = FreshRunDir("e2e");
  const LaunchResult result = Launch(
      "expert/fixed_switching", {"--set", "tasks=[red_cube_on_plate, bottle_in_basket]", "--set", "trials=1"}, run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  ExpectEveryChannelAndEveryStateImaged(run, log);
  const nlohmann::json results = Results(run);
  ASSERT_EQ(results["episodes"].size(), 2u);
  const auto commands = CommandsByEpisode(log);
  const auto ends = EpisodeEnds(log);
  ASSERT_EQ(ends.size(), 2u);
  for (int64_t episode = 1; episode <= 2; ++episode) {
    const nlohmann::json& record = results["episodes"][episode - 1];
    const episode_t& end = ends.at(episode);
    EXPECT_TRUE(end.success);
    EXPECT_EQ(record["steps"].get<int>(), end.steps);
    EXPECT_EQ(record["success"].get<bool>(), end.success);
    ASSERT_TRUE(commands.count(episode));
    ASSERT_NO_FATAL_FAILURE(ExpectOneCommandPerTickAndFusedHandoffs(record, end, commands.at(episode)));
  }
  ExpectFusedActionsAreTheMeanOfTheirChunks(log);
}

// Two arms through the process set (issue 18): Stack Bowls Two on two RM75s with the
// bimanual expert. Every ARM_JOINTS holds both arms (14 joints, 4 fingers), every
// ROBOT_STATE both end effectors, every ARM_COMMAND 14 entries and every JOINT_COMMAND
// 14 joint targets; the episode succeeds, as in-process on the same seed.
TEST_F(ProcessSet, TwoArmsRunThroughEveryNodeWithFourteenDimensionalActions) {
  const std::string run = FreshRunDir("dual_arm");
  const LaunchResult result =
      Launch("dual_arm/expert_s2_only", {"--set", "trials=1", "--set", "log.cameras=false"}, run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json results = Results(run);
  ASSERT_EQ(results["episodes"].size(), 1u);
  EXPECT_TRUE(results["episodes"][0]["success"].get<bool>()) << results["episodes"][0].dump();
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  const auto joints = DecodeAll<arm_joints_t>(log, ch::kArmJoints);
  const auto states = DecodeAll<robot_state_t>(log, ch::kRobotState);
  const auto commands = DecodeAll<arm_command_t>(log, ch::kArmCommand);
  const auto targets = DecodeAll<joint_command_t>(log, ch::kJointCommand);
  ASSERT_FALSE(joints.empty());
  ASSERT_FALSE(states.empty());
  ASSERT_FALSE(commands.empty());
  ASSERT_FALSE(targets.empty());
  for (const arm_joints_t& m : joints) {
    EXPECT_EQ(m.num_arms, 2);
    EXPECT_EQ(m.num_joints, 14);
    EXPECT_EQ(m.num_fingers, 4);
  }
  for (const robot_state_t& m : states) {
    ASSERT_EQ(m.num_arms, 2);
    EXPECT_EQ(m.num_joints, 14);
    // The arms stand apart: left (+y) and right (-y) of the table's centre line.
    EXPECT_GT(m.ee_position_m[0][1] - m.ee_position_m[1][1], 0.1) << "tick " << m.tick;
  }
  for (const arm_command_t& m : commands) EXPECT_EQ(m.action_dim, 14) << "tick " << m.tick;
  for (const joint_command_t& m : targets) {
    EXPECT_EQ(m.num_joints, 14);
    EXPECT_EQ(m.num_fingers, 2);
  }
}

std::vector<std::pair<int, std::vector<double>>> SimStates(const std::vector<LoggedEvent>& log) {
  std::vector<std::pair<int, std::vector<double>>> states;
  std::set<std::pair<int64_t, int>> seen;
  for (const sim_state_t& m : DecodeAll<sim_state_t>(log, ch::kSimState)) {
    if (!seen.insert({m.episode_id, m.tick}).second) continue;  // re-published after a wait
    std::vector<double> payload = m.qpos;
    payload.insert(payload.end(), m.qvel.begin(), m.qvel.end());
    payload.push_back(static_cast<double>(m.utime));
    states.emplace_back(m.tick, payload);
  }
  return states;
}

TEST_F(ProcessSet, LockstepRunsWithTheSameSeedsAreIdentical) {
  const std::vector<std::string> args = {"--set", "tasks=[blue_cube_in_bowl]", "--set", "trials=1"};
  const std::string first = FreshRunDir("determinism_a"), second = FreshRunDir("determinism_b");
  ASSERT_EQ(Launch("expert/fixed_switching", args, first).exit_code, 0);
  ASSERT_EQ(Launch("expert/fixed_switching", args, second).exit_code, 0);
  const auto a = SimStates(ReadLog(first + "/log.lcm"));
  const auto b = SimStates(ReadLog(second + "/log.lcm"));
  ASSERT_GT(a.size(), 20u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].first, b[i].first);
    ASSERT_EQ(a[i].second, b[i].second) << "SIM_STATE of tick " << a[i].first << " differs";
  }
}

// lcm_buses: split (issue 19) puts SIM_STATE, ARM_JOINTS, JOINT_COMMAND and CAMERAS on
// buses of their own: each is recorded only in its own log.<CHANNEL>.lcm, the run's log
// still holds every channel, and the episodes are those of one shared bus, tick for tick.
TEST_F(ProcessSet, SplitBusesRunTheSameEpisodesAsOneSharedBusAndLogEveryChannel) {
  const std::vector<std::string> args = {"--set", "tasks=[blue_cube_in_bowl, bottle_in_basket]", "--set", "trials=1"};
  const std::string shared = FreshRunDir("buses_shared"), split = FreshRunDir("buses_split");
  std::vector<std::string> shared_args = args, split_args = args;
  shared_args.insert(shared_args.end(), {"--set", "lcm_buses=shared"});
  split_args.insert(split_args.end(), {"--set", "lcm_buses=split"});
  ASSERT_EQ(Launch("expert/fixed_switching", shared_args, shared).exit_code, 0);
  ASSERT_EQ(Launch("expert/fixed_switching", split_args, split).exit_code, 0);

  const std::vector<LoggedEvent> log = ReadLog(split + "/log.lcm");
  const auto a = SimStates(ReadLog(shared + "/log.lcm")), b = SimStates(log);
  ASSERT_GT(a.size(), 40u);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].first, b[i].first);
    ASSERT_EQ(a[i].second, b[i].second) << "SIM_STATE of tick " << a[i].first << " differs";
  }
  const nlohmann::json one = Results(shared).at("episodes"), many = Results(split).at("episodes");
  ASSERT_EQ(one.size(), 2u);
  ASSERT_EQ(many.size(), 2u);
  for (size_t e = 0; e < one.size(); ++e) {
    EXPECT_TRUE(many[e].at("success").get<bool>());
    for (const char* field : {"task", "seed", "success", "reason", "steps", "slow_calls", "fast_calls",
                              "n_slow_actions", "n_fast_actions", "n_fused_actions", "idle_ticks"}) {
      EXPECT_EQ(one[e].at(field), many[e].at(field)) << field << " of episode " << e;
    }
  }

  ExpectEveryChannel(log);
  std::filesystem::copy_file(split + "/log.lcm", split + "/main_only.lcm");
  std::set<std::string> main_channels;
  for (const LoggedEvent& event : ReadLog(split + "/main_only.lcm")) main_channels.insert(event.channel);
  for (const char* channel : {ch::kSimState, ch::kArmJoints, ch::kJointCommand, ch::kCameras}) {
    EXPECT_FALSE(main_channels.count(channel)) << channel << " is on the shared bus";
    std::set<std::string> on_bus;
    for (const LoggedEvent& event : ReadLog(split + "/log." + channel + ".lcm")) on_bus.insert(event.channel);
    on_bus.erase("LCM_SELF_TEST");
    EXPECT_EQ(on_bus, (std::set<std::string>{channel}));
  }
  EXPECT_TRUE(main_channels.count(ch::kRobotState));
  EXPECT_TRUE(main_channels.count(ch::kArmCommand));
}

// One single-episode S2-only expert run of blue_cube_in_bowl with modelled latency,
// launched twice: its commands by tick and its results.json episode; asserts the
// episode succeeded, one command per tick, and the same SIM_STATEs in both runs.
struct LatencyRun {
  std::map<int, std::vector<arm_command_t>> ticks;
  nlohmann::json episode;
  int steps = 0;
};

LatencyRun RunTwiceWithLatency(const std::string& name, const std::vector<std::string>& extra) {
  std::vector<std::string> args = {
      "--set", "tasks=[blue_cube_in_bowl]", "--set", "trials=1",
      "--set", "render.enabled=false",      "--set", "slow_policy.latency={kind: fixed, mean_ms: 120}"};
  args.insert(args.end(), extra.begin(), extra.end());
  const std::string first = FreshRunDir(name + "_a"), second = FreshRunDir(name + "_b");
  LatencyRun run;
  EXPECT_EQ(Launch("expert/s2_only", args, first).exit_code, 0);
  EXPECT_EQ(Launch("expert/s2_only", args, second).exit_code, 0);
  const std::vector<LoggedEvent> log = ReadLog(first + "/log.lcm");
  const auto commands = CommandsByEpisode(log);
  EXPECT_EQ(commands.size(), 1u);
  if (commands.size() != 1u) return run;
  run.ticks = commands.begin()->second;
  run.episode = Results(first).at("episodes").at(0);
  run.steps = run.episode.at("steps");
  EXPECT_TRUE(run.episode.at("success").get<bool>()) << run.episode.dump();
  EXPECT_EQ(run.episode.at("reason"), "success");  // idle ticks are not holds: no fault
  EXPECT_EQ(static_cast<int>(run.ticks.size()), run.steps);
  const auto a = SimStates(log), b = SimStates(ReadLog(second + "/log.lcm"));
  EXPECT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
    EXPECT_EQ(a[i].second, b[i].second) << "SIM_STATE of tick " << a[i].first;
  }
  return run;
}

// A prefetching run's commands after its first wait of `first_wait` ticks (WAIT, then
// slow only): asserts that every decision but the last ran `per_decision` actions, and
// that the episode's steps add up; returns the number of decisions and the last's actions.
std::pair<long long, int> ExpectWholeDecisions(const std::map<int, std::vector<arm_command_t>>& ticks, int first_wait,
                                               int per_decision, long long steps) {
  std::map<int64_t, int> actions_per_decision;
  for (const auto& [tick, sent] : ticks) {
    const int8_t expected = tick < first_wait ? int8_t{arm_command_t::SOURCE_WAIT} : kSlow;
    EXPECT_EQ(sent.front().source, expected) << "tick " << tick;
    if (tick >= first_wait) ++actions_per_decision[sent.front().decision_id];
  }
  const long long decisions = static_cast<long long>(actions_per_decision.size());
  EXPECT_GE(decisions, 2);
  int last_count = 0, k = 0;
  for (const auto& [decision, count] : actions_per_decision) {
    if (++k < decisions) {
      EXPECT_EQ(count, per_decision) << "decision " << decision;
    }
    last_count = count;
  }
  EXPECT_EQ(steps, first_wait + per_decision * (decisions - 1) + last_count);
  return {decisions, last_count};
}

// Modelled latency, lockstep, hold (issue 13): a fixed 120 ms slow latency delivers each
// chunk 3 ticks after its boundary, so an S2-only expert episode runs as
// (WAIT WAIT WAIT, 5 slow actions) per chunk; the same seeds give the same log twice.
TEST_F(ProcessSet, ModelledSlowLatencyHoldsTheArmThreeTicksPerChunk) {
  const LatencyRun run = RunTwiceWithLatency("latency", {});
  ASSERT_GT(run.steps, 0);
  for (const auto& [tick, sent] : run.ticks) {
    const int8_t expected = tick % 8 < 3 ? int8_t{arm_command_t::SOURCE_WAIT} : kSlow;
    EXPECT_EQ(sent.front().source, expected) << "tick " << tick;
  }
  const long long slow_calls = run.episode.at("slow_calls");
  EXPECT_EQ(slow_calls, (run.steps + 7) / 8);
  EXPECT_EQ(run.episode.at("idle_ticks").get<long long>(), 3 * slow_calls);
  EXPECT_EQ(run.episode.at("dropped_actions").get<long long>(), 0);
}

// Modelled latency, lockstep, continue with prefetch 3 (issue 13): each decision opens
// when 3 actions are left, its 8-action chunk is delivered 3 ticks later with its first
// 3 (stale) actions dropped, so after the first wait the arm never idles and every
// decision runs 5 actions; the same seeds give the same log twice.
TEST_F(ProcessSet, PrefetchHidesAModelledSlowLatencyAndDropsTheStaleActions) {
  const LatencyRun run = RunTwiceWithLatency("prefetch", {"--set", "slow_policy.executable=8", "--set",
                                                          "while_waiting=continue", "--set", "prefetch_ticks=3"});
  ASSERT_GT(run.steps, 0);
  // Decision k (k = 0, 1, ...) runs ticks 3 + 5k .. 7 + 5k; the last may be cut short by the success.
  const auto [decisions, last_count] = ExpectWholeDecisions(run.ticks, 3, 5, run.steps);
  // The last decision opened its successor at its third action (3 left in the queue).
  EXPECT_EQ(run.episode.at("slow_calls").get<long long>(), decisions + (last_count >= 3 ? 1 : 0));
  EXPECT_EQ(run.episode.at("idle_ticks").get<long long>(), 3);
  // 3 stale actions per decision that ran to its end (the running one is not counted).
  EXPECT_EQ(run.episode.at("dropped_actions").get<long long>(), 3 * (decisions - 1));
}

// Prefetch for the fast slot (issue 13): System 1's latency is absorbed within the tick,
// so a fast chunk needs no prefetch. With prefetch_ticks 3 alone an S1-only expert whose
// slot executes 4 decides again after each chunk's first action (every decision runs one
// action, the rest superseded); fast_prefetch_ticks 0 lets each chunk run out first
// (every decision but the last runs 4), with no idle tick in either.
TEST_F(ProcessSet, FastPrefetchZeroLetsAFastChunkRunOutBeforeTheNextDecision) {
  for (const bool fast_prefetch_zero : {false, true}) {
    std::vector<std::string> args = {"--set", "tasks=[blue_cube_in_bowl]", "--set", "trials=1",
                                     "--set", "render.enabled=false",      "--set", "fast_policy.executable=4",
                                     "--set", "while_waiting=continue",    "--set", "prefetch_ticks=3"};
    if (fast_prefetch_zero) args.insert(args.end(), {"--set", "fast_prefetch_ticks=0"});
    const std::string run = FreshRunDir(fast_prefetch_zero ? "fast_prefetch_0" : "fast_prefetch_default");
    const LaunchResult result = Launch("expert/s1_only", args, run);
    ASSERT_EQ(result.exit_code, 0) << result.output;
    const auto commands = CommandsByEpisode(ReadLog(run + "/log.lcm"));
    ASSERT_EQ(commands.size(), 1u);
    const nlohmann::json episode = Results(run).at("episodes").at(0);
    ASSERT_TRUE(episode.at("success").get<bool>()) << episode.dump();
    const long long steps = episode.at("steps");
    std::map<int64_t, int> actions_per_decision;
    for (const auto& [tick, sent] : commands.begin()->second) {
      EXPECT_EQ(sent.front().source, kFast) << "tick " << tick;
      ++actions_per_decision[sent.front().decision_id];
    }
    const int per_decision = fast_prefetch_zero ? 4 : 1;
    long long k = 0, ticks = 0;
    for (const auto& [decision, count] : actions_per_decision) {
      if (++k < static_cast<long long>(actions_per_decision.size())) {
        EXPECT_EQ(count, per_decision) << "decision " << decision << (fast_prefetch_zero ? " (fast prefetch 0)" : "");
      }
      ticks += count;
    }
    EXPECT_EQ(ticks, steps);
    EXPECT_EQ(static_cast<long long>(actions_per_decision.size()), (steps + per_decision - 1) / per_decision);
    EXPECT_EQ(episode.at("idle_ticks").get<long long>(), 0);
  }
}

// A learned System 2 whose chunks lead their observation by 3 ticks (manifest action_lead,
// here models/s2's weights under a manifest that says so), with a fixed 120 ms latency
// and prefetch 3: each chunk is delivered 3 ticks after its observation, exactly when its
// first action is due, so nothing is dropped; the decision opens with 3 actions left,
// which run while it computes, and every decision runs all 8 of its actions.
TEST_F(ProcessSet, PrefetchWithALeadingModelDropsNothingAndRunsWholeChunks) {
  const std::string model = FreshRunDir("lead_model");
  std::filesystem::create_directories(model);
  const std::string bundled = SourceDir() + "/models/s2";
  std::filesystem::create_symlink(bundled + "/model.pt", model + "/model.pt");
  nlohmann::json manifest = nlohmann::json::parse(std::ifstream(bundled + "/manifest.json"));
  manifest["action_lead"] = 3;
  std::ofstream(model + "/manifest.json") << manifest.dump();
  const std::string run = FreshRunDir("prefetch_lead");
  const LaunchResult result =
      Launch("latency/s2_only_prefetch",
             {"--set", "tasks=[bottle_in_basket]", "--set", "trials=1", "--set", "slow_policy.model=" + model, "--set",
              "slow_policy.latency={kind: fixed, mean_ms: 120}"},
             run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  const std::vector<action_chunk_t> chunks = DecodeAll<action_chunk_t>(log, ch::kActionSlow);
  ASSERT_FALSE(chunks.empty());
  EXPECT_NE(chunks.front().model.find("chunk 8+1 of 10 predicted, from 3 ticks ahead"), std::string::npos)
      << chunks.front().model;
  const auto commands = CommandsByEpisode(log);
  ASSERT_EQ(commands.size(), 1u);
  const nlohmann::json episode = Results(run).at("episodes").at(0);
  ExpectWholeDecisions(commands.begin()->second, 3, 8, episode.at("steps").get<long long>());
  EXPECT_EQ(episode.at("idle_ticks").get<long long>(), 3);
  EXPECT_EQ(episode.at("dropped_actions").get<long long>(), 0);
  // Each boundary's FUSER_QUEUE holds exactly the actions commanded at the ticks from it
  // until its chunk's first (none at the first boundary, then the old chunk's last 3).
  std::map<int64_t, action_chunk_t> queues;
  for (const action_chunk_t& q : DecodeAll<action_chunk_t>(log, ch::kFuserQueue)) queues[q.decision_id] = q;
  const auto& by_tick = commands.begin()->second;
  int checked = 0;
  for (const boundary_t& b : DecodeAll<boundary_t>(log, ch::kBoundary)) {
    if (b.request_count != 1) continue;
    ASSERT_TRUE(queues.count(b.decision_id)) << "no FUSER_QUEUE for decision " << b.decision_id;
    const action_chunk_t& q = queues.at(b.decision_id);
    EXPECT_EQ(q.observation_tick, b.tick);
    EXPECT_EQ(q.num_actions, b.tick == 0 ? 0 : 3) << "boundary at tick " << b.tick;
    for (int a = 0; a < q.num_actions; ++a) {
      const auto command = by_tick.find(b.tick + a);
      if (command == by_tick.end()) continue;  // the episode ended first
      EXPECT_EQ(command->second.front().action, q.actions[a]) << "tick " << b.tick + a;
      ++checked;
    }
  }
  EXPECT_GE(checked, 3);
}

// Modelled latency, realtime, hold (issue 13): the fuser waits out a fixed 120 ms from
// each boundary in wall time, so every chunk's first slow command is logged at least
// 120 ms after its boundary (the logger's receive times, a few ms of slack), the ticks
// before are WAIT, and the episode still succeeds.
TEST_F(ProcessSet, RealtimeModelledSlowLatencyWaitsOutEachChunk) {
  const std::string run = FreshRunDir("realtime_latency");
  const LaunchResult result =
      Launch("expert/s2_only",
             {"--set", "clock=realtime", "--set", "tasks=[blue_cube_in_bowl]", "--set", "trials=1", "--set",
              "render.enabled=false", "--set", "slow_policy.latency={kind: fixed, mean_ms: 120}"},
             run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json episode = Results(run).at("episodes").at(0);
  EXPECT_TRUE(episode.at("success").get<bool>()) << episode.dump();
  std::map<int64_t, int64_t> boundary_us, first_slow_us;
  for (const LoggedEvent& event : ReadLog(run + "/log.lcm")) {
    if (event.channel == channels::kBoundary) {
      boundary_t m;
      ASSERT_GT(m.decode(event.data.data(), 0, static_cast<int>(event.data.size())), 0);
      boundary_us.emplace(m.decision_id, event.timestamp_us);  // the first publication
    } else if (event.channel == channels::kArmCommand) {
      arm_command_t m;
      ASSERT_GT(m.decode(event.data.data(), 0, static_cast<int>(event.data.size())), 0);
      if (m.source == kSlow) first_slow_us.emplace(m.decision_id, event.timestamp_us);
    }
  }
  ASSERT_GE(first_slow_us.size(), 3u);
  for (const auto& [decision, at_us] : first_slow_us) {
    ASSERT_TRUE(boundary_us.count(decision)) << "decision " << decision;
    EXPECT_GE(at_us - boundary_us.at(decision), 115000) << "decision " << decision;
  }
  // 120 ms is more than two 50 ms ticks: at least two WAIT ticks per slow call.
  EXPECT_GE(episode.at("idle_ticks").get<long long>(), 2 * episode.at("slow_calls").get<long long>());
}

// Publishes garbage, wrong-fingerprint messages and NaN actions on every channel while
// an episode runs; nothing may crash and every refusal is counted.
// Issue 17, defect 1: the right fingerprint with every length field near 2^28 (the
// 48-byte JOINT_COMMAND that segfaulted ems_sim), for each channel's own type.
std::vector<std::pair<const char*, std::vector<uint8_t>>> Forgeries() {
  auto forged = [](const auto& message) {
    std::vector<uint8_t> bytes(message.getEncodedSize());
    message.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    bytes.resize(std::max<size_t>(bytes.size(), 64));
    std::fill(bytes.begin() + 8, bytes.end(), uint8_t{0x10});
    return bytes;
  };
  return {{ch::kJointCommand, forged(joint_command_t{})},
          {ch::kSimState, forged(sim_state_t{})},
          {ch::kArmJoints, forged(arm_joints_t{})},
          {ch::kRobotState, forged(robot_state_t{})},
          {ch::kCameras, forged(camera_frame_t{})},
          {ch::kArmCommand, forged(arm_command_t{})},
          {ch::kActionSlow, forged(action_chunk_t{})},
          {ch::kActionFast, forged(action_chunk_t{})},
          {ch::kSwitchDecision, forged(switch_decision_t{})},
          {ch::kTask, forged(task_t{})},
          {ch::kEpisode, forged(episode_t{})}};
}

// One round of garbage on every channel (CAMERAS on its own bus), the forgeries, and a
// NaN action and NaN joints for the current tick (issue 17, defect 2).
void PublishGarbage(lcm::LCM& lcm, lcm::LCM& camera_bus, int tick) {
  static const std::vector<uint8_t> garbage = [] {
    std::vector<uint8_t> bytes(300);
    for (size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<uint8_t>(i * 37 + 11);
    return bytes;
  }();
  static const std::vector<std::pair<const char*, std::vector<uint8_t>>> forgeries = Forgeries();
  auto bus = [&](const char* channel) -> lcm::LCM& { return std::string(channel) == ch::kCameras ? camera_bus : lcm; };
  task_t wrong_type{};
  wrong_type.task_name = "not the type you expect";
  for (const char* channel :
       {ch::kSimState, ch::kArmJoints, ch::kEpisode, ch::kEpisodeControl, ch::kTask, ch::kCameras, ch::kRobotState,
        ch::kBoundary, ch::kSwitchDecision, ch::kActionSlow, ch::kActionFast, ch::kArmCommand, ch::kJointCommand}) {
    bus(channel).publish(channel, garbage.data(), static_cast<unsigned int>(garbage.size()));
    bus(channel).publish(channel, &wrong_type);
  }
  for (const auto& [channel, bytes] : forgeries) {
    bus(channel).publish(channel, bytes.data(), static_cast<unsigned int>(bytes.size()));
  }
  arm_command_t nan{};
  nan.episode_id = 1;
  nan.tick = tick;
  nan.source = kFast;
  nan.action_dim = 7;
  nan.action = {0.1f, std::nanf(""), 0, 0, 0, 0, 1};
  lcm.publish(ch::kArmCommand, &nan);
  // Never turned into a command.
  arm_joints_t nan_joints{};
  nan_joints.episode_id = 1;
  nan_joints.tick = tick;
  nan_joints.num_arms = 1;
  nan_joints.num_joints = 7;
  nan_joints.position_rad.assign(7, std::nan(""));
  nan_joints.velocity_rad_s.assign(7, 0.0);
  nan_joints.num_fingers = 2;
  nan_joints.finger_position_m = {0.04, 0.04};
  lcm.publish(ch::kArmJoints, &nan_joints);
}

// No non-finite joint target, no restart, every process counted bad messages and the arm
// driver refused the NaN actions where they were decoded.
void ExpectGarbageCountedNotFatal(const std::string& run, int nan_sent) {
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  for (const joint_command_t& command : DecodeAll<joint_command_t>(log, ch::kJointCommand)) {
    for (double q : command.joint_target_rad) ASSERT_TRUE(std::isfinite(q)) << "tick " << command.tick;
  }
  const std::string events = ReadFile(run + "/events.txt");
  EXPECT_EQ(events.find("respawn"), std::string::npos) << events;
  std::map<std::string, process_status_t> last_status;
  for (const process_status_t& m : DecodeAll<process_status_t>(log, ch::kProcessStatus)) last_status[m.name] = m;
  for (const char* name : {"sim", "renderer", "state_estimator", "arm_driver", "fuser", "switcher", "slow_policy",
                           "fast_policy", "runner"}) {
    ASSERT_TRUE(last_status.count(name)) << name;
    EXPECT_GT(last_status[name].bad_messages, 0) << name;
  }
  const long long refused = last_status["arm_driver"].rejected_actions;
  EXPECT_GT(refused, 0);
  ::testing::Test::RecordProperty("nan_actions_refused", std::to_string(refused));
  EXPECT_EQ(Results(run)["episodes"].size(), 1u);
  std::printf("garbage test: %d NaN commands sent, %lld refused; bad messages:", nan_sent, refused);
  for (const auto& [name, status] : last_status) {
    std::printf(" %s=%lld", name.c_str(), static_cast<long long>(status.bad_messages));
  }
  std::printf("\n");
}

TEST_F(ProcessSet, GarbageWrongTypesAndNanActionsAreCountedNotFatal) {
  const int port = FreePort();
  const std::string url = LocalUrl(port);
  int camera_port = FreePort();
  while (camera_port == port) camera_port = FreePort();
  const std::string run = FreshRunDir("garbage");
  const pid_t launcher =
      LaunchInBackground("expert/fixed_switching",
                         {"--set", "tasks=[red_cube_in_basket]", "--set", "trials=1", "--set", "lcm_url=" + url,
                          "--set", "lcm_bus_ports={CAMERAS: " + std::to_string(camera_port) + "}"},
                         run);
  lcm::LCM lcm(url);
  ASSERT_TRUE(lcm.good());
  // CAMERAS travels on its own bus (issue 19): its garbage goes there.
  lcm::LCM camera_bus(LocalUrl(camera_port));
  ASSERT_TRUE(camera_bus.good());
  std::atomic<int> latest_tick{-1};
  std::atomic<bool> done{false};
  // A raw handler: the garbage we publish ourselves must not trip a typed decoder here.
  struct Watcher {
    std::atomic<int>* tick;
    void OnState(const lcm::ReceiveBuffer* buffer, const std::string&) {
      sim_state_t m;
      if (lcmtypes::WireLengthsFit("sim_state_t", static_cast<const uint8_t*>(buffer->data), buffer->data_size) &&
          m.decode(buffer->data, 0, static_cast<int>(buffer->data_size)) >= 0) {
        *tick = m.tick;
      }
    }
  } watcher{&latest_tick};
  lcm.subscribe(ch::kSimState, &Watcher::OnState, &watcher);
  std::thread handler([&] {
    while (!done) lcm.handleTimeout(20);
  });
  int nan_sent = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (waitpid(launcher, nullptr, WNOHANG) == 0 && std::chrono::steady_clock::now() < deadline) {
    if (latest_tick >= 0) {
      PublishGarbage(lcm, camera_bus, latest_tick);
      ++nan_sent;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(15));
  }
  done = true;
  handler.join();
  int status = 0;
  waitpid(launcher, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0) << ReadFile(run + "/launch.out");
  ASSERT_GT(nan_sent, 5);
  ExpectGarbageCountedNotFatal(run, nan_sent);
}

// `ems analyze RUN --strict` (output in RUN/analyze.txt): the log's recomputed metrics
// match results.json.
bool AnalyzeStrictPasses(const std::string& run) {
  const std::string command =
      BinDir() + "/ems_analyze " + run + " --strict --out " + run + "/report > " + run + "/analyze.txt 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

// The pid of a running process whose command line contains every one of `parts`, or -1.
int PidWithCommandLine(const std::vector<std::string>& parts) {
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string pid = entry.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string command = ReadFile(entry.path().string() + "/cmdline");
    std::replace(command.begin(), command.end(), '\0', ' ');
    bool all = !command.empty();
    for (const std::string& part : parts) all = all && command.find(part) != std::string::npos;
    if (all) return std::stoi(pid);
  }
  return -1;
}

// Watches a background launch on `url` and kill -9s the process `name` (its pid from
// PROCESS_STATUS, or from `find_pid` for a process that sends none, such as the stock
// lcm-logger) once the slow policy has answered an observation from tick 10 on.
// Returns the killed pid, or -1 if that never happened within 60 s.
int KillOnceSlowPolicyActs(const std::string& url, pid_t launcher, const std::string& name,
                           const std::function<int()>& find_pid = {}) {
  lcm::LCM lcm(url);
  if (!lcm.good()) return -1;
  struct Watcher {
    std::string name;
    int pid = -1;
    int slow_chunks = 0;
    void OnStatus(const lcm::ReceiveBuffer*, const std::string&, const process_status_t* m) {
      if (m->name == name) pid = m->pid;
    }
    void OnChunk(const lcm::ReceiveBuffer*, const std::string&, const action_chunk_t* m) {
      if (m->observation_tick >= 10) ++slow_chunks;
    }
  } watcher;
  watcher.name = name;
  lcm.subscribe(ch::kProcessStatus, &Watcher::OnStatus, &watcher);
  lcm.subscribe(ch::kActionSlow, &Watcher::OnChunk, &watcher);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline && waitpid(launcher, nullptr, WNOHANG) == 0) {
    lcm.handleTimeout(10);
    if (find_pid && watcher.slow_chunks > 0) watcher.pid = find_pid();
    if (watcher.slow_chunks > 0 && watcher.pid > 0) {
      kill(watcher.pid, SIGKILL);
      return watcher.pid;
    }
  }
  return -1;
}

// kill -9 of slow_policy mid-episode: the launcher respawns it, the fuser re-requests,
// the episode ends (success or fault) and the world's ticks have no gap.
TEST_F(ProcessSet, KilledSlowPolicyIsRespawnedAndTheEpisodeFinishes) {
  const int port = FreePort();
  const std::string url = LocalUrl(port);
  const std::string run = FreshRunDir("kill");
  const pid_t launcher = LaunchInBackground(
      "expert/s2_only", {"--set", "tasks=[red_cube_on_plate]", "--set", "trials=1", "--set", "lcm_url=" + url}, run);
  const int killed_pid = KillOnceSlowPolicyActs(url, launcher, "slow_policy");
  ASSERT_GT(killed_pid, 0) << "never saw the slow policy act";
  const int exit_code = WaitLauncher(launcher, 120);
  ASSERT_EQ(exit_code, 0) << ReadFile(run + "/launch.out");
  const std::string events = ReadFile(run + "/events.txt");
  EXPECT_NE(events.find("slow_policy: exit 137 (signal 9), respawn"), std::string::npos) << events;
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  // The fuser re-requested the boundary the dead policy could not answer.
  int rerequests = 0;
  for (const boundary_t& m : DecodeAll<boundary_t>(log, ch::kBoundary)) rerequests += m.request_count > 1;
  EXPECT_GT(rerequests, 0);
  // No gap: SIM_STATE ticks 0 .. steps are all there.
  const auto ends = EpisodeEnds(log);
  ASSERT_EQ(ends.size(), 1u);
  std::set<int> ticks;
  for (const sim_state_t& m : DecodeAll<sim_state_t>(log, ch::kSimState)) ticks.insert(m.tick);
  for (int tick = 0; tick <= ends.begin()->second.steps; ++tick) EXPECT_TRUE(ticks.count(tick)) << "gap at " << tick;
  const nlohmann::json results = Results(run);
  const std::string reason = results["episodes"][0]["reason"].get<std::string>();
  EXPECT_TRUE(reason == "success" || reason == "fault") << reason;
  std::printf("kill test: killed pid %d; %d boundary re-requests; episode %s in %d steps\n", killed_pid, rerequests,
              reason.c_str(), ends.begin()->second.steps);
}

// Issue 17, defect 3: a restarted fuser numbered its decisions from 1 again, and the
// switcher and the policies answered them from their caches (a slow chunk observed at
// tick 0 was executed at ticks 16-20). Its decision ids now start past its earlier
// incarnation's, so every executed slow action comes from a chunk observed at most one
// chunk earlier.
TEST_F(ProcessSet, KilledFuserIsRespawnedAndNeverExecutesAStaleChunk) {
  const int port = FreePort();
  const std::string url = LocalUrl(port);
  const std::string run = FreshRunDir("kill_fuser");
  const pid_t launcher = LaunchInBackground("expert/s2_only",
                                            {"--set", "tasks=[red_cube_on_plate]", "--set", "trials=1", "--set",
                                             "lcm_url=" + url, "--set", "render.enabled=false"},
                                            run);
  const int killed_pid = KillOnceSlowPolicyActs(url, launcher, "fuser");
  ASSERT_GT(killed_pid, 0) << "never saw the fuser at work";
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(run + "/launch.out");
  EXPECT_NE(ReadFile(run + "/events.txt").find("fuser: exit 137 (signal 9), respawn"), std::string::npos);
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  std::map<int64_t, int> observed;  // slow decision id -> observation tick of its chunk
  for (const action_chunk_t& m : DecodeAll<action_chunk_t>(log, ch::kActionSlow))
    observed.emplace(m.decision_id, m.observation_tick);
  int slow_commands = 0;
  bool restarted_ids = false;
  for (const arm_command_t& m : DecodeAll<arm_command_t>(log, ch::kArmCommand)) {
    if (m.source != kSlow) continue;
    ++slow_commands;
    restarted_ids = restarted_ids || m.decision_id > 1000000;
    ASSERT_TRUE(observed.count(m.decision_id)) << "tick " << m.tick << " decision " << m.decision_id;
    const int age = m.tick - observed.at(m.decision_id);
    EXPECT_TRUE(age >= 0 && age < 6) << "tick " << m.tick << " executed a chunk observed at tick "
                                     << observed.at(m.decision_id);
  }
  EXPECT_GT(slow_commands, 10);
  EXPECT_TRUE(restarted_ids) << "the respawned fuser's decisions should be numbered from 1000001";
}

// Issue 17, defect 6: a stalled episode (here the fuser is killed and not respawned, so
// no tick is commanded) is STOPped by the runner, and results.json takes the ticks the
// world executed from its EPISODE end, the count the log gives: analyze --strict agrees.
// Realtime, where the world keeps ticking with the arm held, so the last commanded
// tick + 1 (what the runner used to record) falls short of it.
TEST_F(ProcessSet, StalledEpisodeIsAFaultWithTheWorldsStepsInResultsAndLog) {
  const int port = FreePort();
  const std::string url = LocalUrl(port);
  const std::string run = FreshRunDir("stall");
  const pid_t launcher =
      LaunchInBackground("expert/s2_only",
                         {"--set", "tasks=[red_cube_on_plate]", "--set", "trials=1", "--set", "lcm_url=" + url, "--set",
                          "clock=realtime", "--set", "render.enabled=false", "--set", "timeouts.stall_s=2", "--set",
                          "processes.fuser.restart={when: never}"},
                         run);
  ASSERT_GT(KillOnceSlowPolicyActs(url, launcher, "fuser"), 0) << "never saw the fuser at work";
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(run + "/launch.out");
  const nlohmann::json episode = Results(run).at("episodes").at(0);
  EXPECT_EQ(episode.at("reason"), "fault");
  const auto ends = EpisodeEnds(ReadLog(run + "/log.lcm"));
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_EQ(episode.at("steps").get<int>(), ends.begin()->second.steps);
  EXPECT_TRUE(AnalyzeStrictPasses(run)) << ReadFile(run + "/analyze.txt");
}

// Issue 17, defect 4: kill -9 of the sim mid-episode. The respawned world has lost the
// episode; the runner records it as a fault at once (not after the 30 s stall limit),
// results.json and the log agree on it, and the next episode runs in the new world.
TEST_F(ProcessSet, KilledSimFaultsItsEpisodeAtOnceAndTheNextOneRuns) {
  const int port = FreePort();
  const std::string url = LocalUrl(port);
  const std::string run = FreshRunDir("kill_sim");
  const pid_t launcher = LaunchInBackground("expert/s2_only",
                                            {"--set", "tasks=[red_cube_on_plate]", "--set", "trials=2", "--set",
                                             "lcm_url=" + url, "--set", "render.enabled=false"},
                                            run);
  ASSERT_GT(KillOnceSlowPolicyActs(url, launcher, "sim"), 0) << "never saw the sim at work";
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(run + "/launch.out");
  const nlohmann::json episodes = Results(run).at("episodes");
  ASSERT_EQ(episodes.size(), 2u);
  EXPECT_EQ(episodes[0].at("reason"), "fault");
  EXPECT_TRUE(episodes[1].at("success").get<bool>()) << episodes[1].dump();
  EXPECT_NE(ReadFile(run + "/runner.stderr").find("the world restarted"), std::string::npos)
      << ReadFile(run + "/runner.stderr");
  EXPECT_TRUE(AnalyzeStrictPasses(run)) << ReadFile(run + "/analyze.txt");
}

// Issue 17, defect 5 (the logger half): kill -9 of lcm-logger mid-episode. The launcher
// respawns it into log.part1.lcm, the run completes, and every reader takes log.lcm and
// its part as one log: both episodes' ends are in it, the second episode (all of it after
// the respawn) has every SIM_STATE tick, and the first loses one stretch of ticks (what
// the killed logger had not flushed, up to 20 ms, and the respawn gap: ~70 ms here, 14
// lockstep ticks) and nothing after it.
TEST_F(ProcessSet, KilledLoggerIsRespawnedIntoANewLogPartReadAsOneLog) {
  const int port = FreePort();
  const std::string url = LocalUrl(port);
  const std::string run = FreshRunDir("kill_logger");
  const pid_t launcher =
      LaunchInBackground("expert/s2_only",
                         {"--set", "tasks=[red_cube_on_plate]", "--set", "trials=2", "--set", "lcm_url=" + url, "--set",
                          "render.enabled=false", "--set", "log.mirror=false"},
                         run);
  const auto logger_pid = [&] { return PidWithCommandLine({"lcm-logger", run + "/log.lcm"}); };
  ASSERT_GT(KillOnceSlowPolicyActs(url, launcher, "lcm-logger", logger_pid), 0) << "never saw the logger";
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(run + "/launch.out");
  const std::string events = ReadFile(run + "/events.txt");
  EXPECT_NE(events.find("lcm-logger: exit 137 (signal 9), respawn"), std::string::npos) << events;
  EXPECT_NE(events.find("lcm-logger: respawned, pid"), std::string::npos) << events;
  ASSERT_TRUE(std::filesystem::exists(run + "/log.part1.lcm"));
  ASSERT_EQ(Results(run).at("episodes").size(), 2u);
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  const auto ends = EpisodeEnds(log);
  ASSERT_EQ(ends.size(), 2u);
  std::map<int64_t, std::set<int>> ticks;  // episode -> SIM_STATE ticks
  for (const sim_state_t& m : DecodeAll<sim_state_t>(log, ch::kSimState)) ticks[m.episode_id].insert(m.tick);
  for (int tick = 0; tick <= ends.at(2).steps; ++tick) EXPECT_TRUE(ticks[2].count(tick)) << "episode 2 gap at " << tick;
  int missing = 0, stretches = 0;
  for (int tick = 0; tick <= ends.at(1).steps; ++tick) {
    const bool lost = !ticks[1].count(tick);
    stretches += lost && (tick == 0 || ticks[1].count(tick - 1));
    missing += lost;
  }
  EXPECT_LE(stretches, 1) << "the kill should cost one contiguous stretch of episode 1, not " << stretches;
  EXPECT_LT(missing, ends.at(1).steps) << "episode 1's ticks after the respawn are in log.part1.lcm";
  std::printf("logger kill: episode 1 lost %d of %d SIM_STATE ticks\n", missing, ends.at(1).steps + 1);
}

// Kills the logger writing `file` (of the run's folder) once the slow policy acts, with
// log.mirror: true and `extra` settings. The mirror loggers heard what the killed logger
// had not flushed and what came during its respawn; every reader fills the gap from
// them, so the log holds every SIM_STATE tick of both episodes once and agrees with
// results.json (analyze --strict).
void ExpectKilledLoggerLosesNothing(const std::string& name, const std::string& file,
                                    const std::vector<std::string>& extra) {
  const int port = FreePort();
  const std::string url = LocalUrl(port);
  const std::string run = FreshRunDir(name);
  std::vector<std::string> args = {
      "--set", "tasks=[red_cube_on_plate]", "--set", "trials=2",       "--set", "lcm_url=" + url,
      "--set", "render.enabled=false",      "--set", "log.mirror=true"};
  args.insert(args.end(), extra.begin(), extra.end());
  const pid_t launcher = LaunchInBackground("expert/s2_only", args, run);
  const auto logger_pid = [&] { return PidWithCommandLine({"lcm-logger", run + "/" + file}); };
  ASSERT_GT(KillOnceSlowPolicyActs(url, launcher, "lcm-logger", logger_pid), 0) << "never saw the logger";
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(run + "/launch.out");
  const std::string part = file.substr(0, file.size() - 4) + ".part1.lcm";
  ASSERT_TRUE(std::filesystem::exists(run + "/" + part)) << part;
  ASSERT_TRUE(std::filesystem::exists(run + "/mirror/" + file));
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  const auto ends = EpisodeEnds(log);
  ASSERT_EQ(ends.size(), 2u);
  // episode -> SIM_STATE ticks (with the sim's occasional re-publications)
  std::map<int64_t, std::multiset<int>> ticks;
  for (const sim_state_t& m : DecodeAll<sim_state_t>(log, ch::kSimState)) ticks[m.episode_id].insert(m.tick);
  for (int episode = 1; episode <= 2; ++episode) {
    for (int tick = 0; tick <= ends.at(episode).steps; ++tick) {
      EXPECT_GE(ticks.at(episode).count(tick), 1u) << "episode " << episode << " tick " << tick;
    }
  }
  // The gap came from the mirror (and nothing twice: --strict compares every count with results.json).
  logger::LcmLogReader reader(run + "/log.lcm");
  while (reader.Next() != nullptr) {
  }
  EXPECT_GT(reader.summary().filled_from_mirror, 0);
  EXPECT_TRUE(AnalyzeStrictPasses(run)) << ReadFile(run + "/analyze.txt");
}

TEST_F(ProcessSet, KilledLoggerLosesNothingWithAMirror) {
  ExpectKilledLoggerLosesNothing("kill_logger_mirror", "log.lcm", {});
}

// Under lcm_buses: split SIM_STATE has a bus, a logger and a mirror of its own.
TEST_F(ProcessSet, KilledBusLoggerLosesNothingWithItsMirror) {
  ExpectKilledLoggerLosesNothing("kill_bus_logger_mirror", "log.SIM_STATE.lcm", {"--set", "lcm_buses=split"});
}

// Issue 17, defect 5 (the runner half): kill -9 of the runner mid-episode. The launcher
// respawns it; it keeps the episodes of runner_progress.jsonl, takes over the running
// episode with its counts so far from the log, and the run completes with every
// episode: results.json and the log agree (analyze --strict). Realtime, so the episode
// (46 ticks, 2.3 s) is still running when the new runner is up (~1 s after the kill).
TEST_F(ProcessSet, KilledRunnerResumesTheRunningEpisodeFromItsProgressAndTheLog) {
  const int port = FreePort();
  const std::string url = LocalUrl(port);
  const std::string run = FreshRunDir("kill_runner");
  const pid_t launcher =
      LaunchInBackground("expert/s2_only",
                         {"--set", "tasks=[red_cube_on_plate]", "--set", "trials=2", "--set", "lcm_url=" + url, "--set",
                          "render.enabled=false", "--set", "clock=realtime"},
                         run);
  ASSERT_GT(KillOnceSlowPolicyActs(url, launcher, "runner"), 0) << "never saw the runner";
  ASSERT_EQ(WaitLauncher(launcher, 120), 0) << ReadFile(run + "/launch.out");
  EXPECT_NE(ReadFile(run + "/events.txt").find("runner: exit 137 (signal 9), respawn"), std::string::npos)
      << ReadFile(run + "/events.txt");
  const std::string stderr_text = ReadFile(run + "/runner.stderr");
  EXPECT_NE(stderr_text.find("resumed episode 1 at tick"), std::string::npos) << stderr_text;
  const nlohmann::json episodes = Results(run).at("episodes");
  ASSERT_EQ(episodes.size(), 2u);
  for (const nlohmann::json& e : episodes) EXPECT_TRUE(e.at("success").get<bool>()) << e.dump();
  const auto ends = EpisodeEnds(ReadLog(run + "/log.lcm"));
  ASSERT_EQ(ends.size(), 2u);
  EXPECT_EQ(episodes[0].at("steps").get<int>(), ends.at(1).steps);
  EXPECT_TRUE(AnalyzeStrictPasses(run)) << ReadFile(run + "/analyze.txt");
}

TEST_F(ProcessSet, RealtimeRunMeasuresWallClockCompletion) {
  const std::string run = FreshRunDir("realtime");
  const LaunchResult result =
      Launch("expert/fixed_switching",
             {"--set", "clock=realtime", "--set", "tasks=[red_cube_on_plate]", "--set", "trials=1"}, run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const nlohmann::json results = Results(run);
  EXPECT_EQ(results["clock"], "realtime");
  const nlohmann::json& episode = results["episodes"][0];
  // The world ran at 20 Hz of wall time: completion is at least steps x 50 ms.
  EXPECT_GE(episode["completion_s"].get<double>(), 0.05 * episode["steps"].get<int>() - 0.1);
  EXPECT_GT(results["summary"]["f_action_hz"].get<double>(), 10.0);
  EXPECT_LT(results["summary"]["f_action_hz"].get<double>(), 21.0);
}

TEST_F(ProcessSet, BadConfigurationFailsFastWithTheOwnError) {
  const std::string run = FreshRunDir("badconfig");
  const LaunchResult typo = Launch("expert/s1_only", {"--set", "trails=3"}, run);
  EXPECT_EQ(typo.exit_code, 2);
  EXPECT_NE(typo.output.find("trails: unknown key"), std::string::npos) << typo.output;
  const LaunchResult kind = Launch("expert/s1_only", {"--set", "switcher.kind=coin-flip"}, run);
  EXPECT_EQ(kind.exit_code, 2);
  EXPECT_NE(kind.output.find("unknown switcher kind 'coin-flip'"), std::string::npos) << kind.output;
  // A process that cannot start stops the run with that process's own message.
  const LaunchResult broken =
      Launch("expert/s1_only", {"--set", "processes.renderer.flags=[--config, /nonexistent/renderer.json]"}, run);
  EXPECT_EQ(broken.exit_code, 2);
  EXPECT_NE(broken.output.find("--config /nonexistent/renderer.json: cannot read the file"), std::string::npos)
      << broken.output;
}

// --dry-run resolves and checks the experiment and records what would run, and starts
// nothing: no process, no log, no results.
TEST_F(ProcessSet, DryRunWritesTheCommandsAndStartsNothing) {
  const std::string run = FreshRunDir("dry_run");
  const LaunchResult result = Launch("expert/s1_only", {"--set", "trials=2", "--dry-run"}, run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("dry run"), std::string::npos) << result.output;
  const std::string commands = "\n" + ReadFile(run + "/commands.txt");  // each line starts after a newline
  for (const char* process : {"lcm-logger:", "sim:", "renderer:", "state_estimator:", "arm_driver:", "fuser:",
                              "switcher:", "slow_policy:", "fast_policy:", "runner:"}) {
    EXPECT_NE(commands.find(std::string("\n") + process), std::string::npos) << process << " in " << commands;
  }
  // Each configured process's section is its file, named by its command.
  EXPECT_NE(commands.find("ems_runner --config " + run + "/config/runner.json"), std::string::npos) << commands;
  EXPECT_EQ(nlohmann::json::parse(ReadFile(run + "/config/runner.json")).at("trials"), 2);
  for (const char* process : {"sim", "renderer", "fuser", "switcher", "slow_policy", "fast_policy"}) {
    EXPECT_TRUE(std::filesystem::exists(run + "/config/" + process + ".json")) << process;
  }
  EXPECT_NE(ReadFile(run + "/config.yaml").find("trials: 2"), std::string::npos);
  for (const char* absent : {"log.lcm", "results.json", "events.txt", "runner_progress.jsonl", "sim.stderr"}) {
    EXPECT_FALSE(std::filesystem::exists(run + "/" + absent)) << absent;
  }
  // A bad experiment is still the same error, before anything is written.
  const LaunchResult typo = Launch("expert/s1_only", {"--set", "trails=3", "--dry-run"}, FreshRunDir("dry_run_bad"));
  EXPECT_EQ(typo.exit_code, 2);
  EXPECT_NE(typo.output.find("trails: unknown key"), std::string::npos) << typo.output;
}

// The default experiment (./ems demo) runs the bundled learned models: System 2 from
// models/s2 in the slow slot, System 1 from models/s1 in the fast slot, both acting.
TEST_F(ProcessSet, DefaultExperimentRunsTheBundledLearnedModels) {
  const std::string run = FreshRunDir("bundled");
  const LaunchResult result = Launch("ems", {"--set", "tasks=[blue_cube_on_plate]", "--set", "trials=1"}, run);
  ASSERT_EQ(result.exit_code, 0) << result.output;
  const std::vector<LoggedEvent> log = ReadLog(run + "/log.lcm");
  const std::vector<action_chunk_t> slow = DecodeAll<action_chunk_t>(log, ch::kActionSlow);
  const std::vector<action_chunk_t> fast = DecodeAll<action_chunk_t>(log, ch::kActionFast);
  ASSERT_FALSE(slow.empty());
  ASSERT_FALSE(fast.empty());
  // Both are keypoint CNNs (System 2 the larger, predicting 10 actions and sending the 5
  // it executes and 1 for fusion); System 1 executes its 4-action chunks.
  EXPECT_EQ(slow.front().model.rfind("ems-model keypoint-cnn /", 0), 0u) << slow.front().model;
  EXPECT_NE(slow.front().model.find("/models/s2, chunk 5+1 of 10 predicted"), std::string::npos) << slow.front().model;
  EXPECT_EQ(fast.front().model.rfind("ems-model keypoint-cnn /", 0), 0u) << fast.front().model;
  EXPECT_NE(fast.front().model.find("/models/s1, chunk 4+0"), std::string::npos) << fast.front().model;
  for (const action_chunk_t& chunk : slow) EXPECT_EQ(chunk.num_actions, 6);  // 5 executed + 1 for fusion
  for (const action_chunk_t& chunk : fast) EXPECT_EQ(chunk.num_actions, 4);
  // The bundled DQN switcher (models/switcher_dqn) made every decision, with both Q-values.
  const std::vector<switch_decision_t> decisions = DecodeAll<switch_decision_t>(log, ch::kSwitchDecision);
  ASSERT_FALSE(decisions.empty());
  for (const switch_decision_t& d : decisions) {
    EXPECT_EQ(d.algorithm, "dqn");
    EXPECT_EQ(d.num_q, 2);
  }
  EXPECT_EQ(Results(run)["episodes"].size(), 1u);
}

}  // namespace
}  // namespace ems::rig_test
