// Switcher transitions from a small hand-written log: the D4RL-style HDF5 holds
// exactly the boundaries, actions, spread rewards, states and end flags of the log.
#include <H5Cpp.h>

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lcmtypes/channels.h"
#include "ems/arm_command_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "learning/rl/switcher_state.h"
#include "learning/rl/transition_log.h"
#include "lcmtypes/convert.h"
#include "tests/logger/test_log_writer.h"
#include "tests/test_temp.h"

namespace ems::learning::rl {
namespace {

using LogWriter = ems::testing::TestLogWriter;

robot::ArmState StateAt(int tick) {
  robot::ArmState s;
  s.ee_position_m = Eigen::Vector3d(0.03 * tick, -0.1, 1.0);
  s.ee_orientation = Eigen::Quaterniond(0, 1, 0, 0);  // gripper pointing down
  s.finger_left_m = s.finger_right_m = 0.04;
  return s;
}

switch_decision_t Decision(int64_t episode, int tick, int64_t id, int8_t system, int8_t previous) {
  switch_decision_t d{};
  d.episode_id = episode;
  d.tick = tick;
  d.decision_id = id;
  d.system = system;
  d.previous_system = previous;
  d.algorithm = "test";
  return d;
}

void WriteEpisode(LogWriter& log, int64_t id, int steps, const std::vector<switch_decision_t>& decisions, bool success,
                  const std::string& reason) {
  task_t task{};
  task.episode_id = id;
  task.task_name = "red_cube_on_plate";
  task.seed = 100 + id;
  task.max_steps = 20;
  log.Write(ems::channels::kTask, task);
  for (int tick = 0; tick < steps; ++tick) {
    log.Write(ems::channels::kRobotState, ToMessage(StateAt(tick), id, tick, tick * 50000));
    for (const switch_decision_t& d : decisions) {
      if (d.tick == tick) log.Write(ems::channels::kSwitchDecision, d);
    }
  }
  episode_t end{};
  end.episode_id = id;
  end.event = episode_t::EVENT_END;
  end.steps = steps;
  end.success = success;
  end.reason = reason;
  end.reward = success ? 1 : -1;
  log.Write(ems::channels::kEpisode, end);
}

template <typename T>
std::vector<T> Read(const H5::H5File& file, const std::string& name, const H5::PredType& type, size_t count) {
  std::vector<T> values(count);
  file.openDataSet(name).read(values.data(), type);
  return values;
}

TEST(LogTransitions, D4rlFileHoldsExactlyTheLoggedBoundaries) {
  const std::string dir = ems::testing::TempPath("rl_transitions");
  std::filesystem::create_directories(dir);
  const std::string log_path = dir + "/log.lcm", h5_path = dir + "/transitions.h5";
  {
    LogWriter log(log_path);
    // Episode 1: success in 10 ticks; slow at 0, fast at 5 and 6, slow at 7; the
    // decision at 5 is re-sent (same id), as the switcher answers re-requests.
    WriteEpisode(log, 1, 10,
                 {Decision(1, 0, 1, 1, -1), Decision(1, 5, 2, 0, 1), Decision(1, 5, 2, 0, 1), Decision(1, 6, 3, 0, 0),
                  Decision(1, 7, 4, 1, 0)},
                 true, "success");
    WriteEpisode(log, 2, 4, {Decision(2, 0, 5, 0, -1)}, false, "fault");     // skipped
    WriteEpisode(log, 3, 20, {Decision(3, 0, 6, 0, -1)}, false, "timeout");  // one decision, timeout
  }
  RewardConfig reward;
  reward.outcome_reward = 1.0;
  reward.slow_call_cost = 0.05;
  const LogTransitions read = ReadLogTransitions(log_path, "run_a", reward);
  ASSERT_EQ(read.episodes.size(), 2u);
  ASSERT_EQ(read.skipped.size(), 1u);
  EXPECT_NE(read.skipped[0].find("episode 2: ended as a fault"), std::string::npos) << read.skipped[0];
  WriteD4rlHdf5(h5_path, read.episodes, reward);

  H5::H5File file(h5_path, H5F_ACC_RDONLY);
  const size_t n = 5, d = kSwitcherStateDim;
  EXPECT_EQ(Read<int32_t>(file, "actions", H5::PredType::NATIVE_INT32, n), (std::vector<int32_t>{1, 0, 0, 1, 0}));
  const std::vector<float> rewards = Read<float>(file, "rewards", H5::PredType::NATIVE_FLOAT, n);
  // R/T = 0.1 per tick (episode 1); slow decisions pay 0.05; episode 3: -1/20 per tick.
  const std::vector<float> expected_rewards = {0.5f - 0.05f, 0.1f, 0.1f, 0.3f - 0.05f, -1.0f};
  for (size_t i = 0; i < n; ++i) EXPECT_FLOAT_EQ(rewards[i], expected_rewards[i]) << "row " << i;
  EXPECT_EQ(Read<uint8_t>(file, "terminals", H5::PredType::NATIVE_UINT8, n), (std::vector<uint8_t>{0, 0, 0, 1, 0}));
  EXPECT_EQ(Read<uint8_t>(file, "timeouts", H5::PredType::NATIVE_UINT8, n), (std::vector<uint8_t>{0, 0, 0, 0, 1}));
  EXPECT_EQ(Read<int32_t>(file, "infos/steps", H5::PredType::NATIVE_INT32, n), (std::vector<int32_t>{5, 1, 1, 3, 20}));
  EXPECT_EQ(Read<int32_t>(file, "infos/ticks", H5::PredType::NATIVE_INT32, n), (std::vector<int32_t>{0, 5, 6, 7, 0}));
  EXPECT_EQ(Read<int32_t>(file, "infos/episode", H5::PredType::NATIVE_INT32, n), (std::vector<int32_t>{0, 0, 0, 0, 1}));

  const std::vector<float> obs = Read<float>(file, "observations", H5::PredType::NATIVE_FLOAT, n * d);
  const std::vector<float> next = Read<float>(file, "next_observations", H5::PredType::NATIVE_FLOAT, n * d);
  const int ticks[] = {0, 5, 6, 7, 0};
  const int previous[] = {-1, 1, 0, 0, -1};
  for (size_t i = 0; i < n; ++i) {
    const Vector expected =
        NormalizedSwitcherState(StateAt(ticks[i]), ticks[i], 20, previous[i], DefaultStateNormalization());
    for (size_t k = 0; k < d; ++k) EXPECT_FLOAT_EQ(obs[i * d + k], static_cast<float>(expected[k])) << i << "," << k;
    if (i < 3) {  // s' is the next boundary's state
      for (size_t k = 0; k < d; ++k) EXPECT_FLOAT_EQ(next[i * d + k], obs[(i + 1) * d + k]);
    }
  }
  // By hand: ee_x = 0.03 * 5 m normalised by 0.3 m; progress 5/20 -> -0.5; previous slow.
  EXPECT_FLOAT_EQ(obs[1 * d + 0], 0.5f);
  EXPECT_FLOAT_EQ(obs[1 * d + 25], -0.5f);
  EXPECT_FLOAT_EQ(obs[1 * d + 26], -1.0f);
  EXPECT_FLOAT_EQ(obs[1 * d + 27], 1.0f);
  EXPECT_FLOAT_EQ(obs[0 * d + 26], -1.0f);  // episode start: no previous system
  EXPECT_FLOAT_EQ(obs[0 * d + 27], -1.0f);

  const D4rlData back = ReadD4rlHdf5(h5_path);
  ASSERT_EQ(back.transitions.size(), n);
  EXPECT_TRUE(back.transitions[3].done);
  EXPECT_TRUE(back.transitions[4].done);  // timeouts are not bootstrapped either
  EXPECT_FALSE(back.transitions[0].done);
  EXPECT_EQ(back.episodes[1]["reason"], "timeout");
}

TEST(LogTransitions, IdleTicksInTheLogAreChargedToTheirDecision) {
  const std::string dir = ems::testing::TempPath("rl_transitions_idle");
  std::filesystem::create_directories(dir);
  const std::string log_path = dir + "/log.lcm";
  {
    LogWriter log(log_path);
    // Slow at 0 (the arm waits at ticks 0-2), fast at 5, slow at 7 (waits at 7 and 8).
    WriteEpisode(log, 1, 10, {Decision(1, 0, 1, 1, -1), Decision(1, 5, 2, 0, 1), Decision(1, 7, 3, 1, 0)}, true,
                 "success");
    for (int tick = 0; tick < 10; ++tick) {
      arm_command_t command{};
      command.episode_id = 1;
      command.tick = tick;
      command.source = (tick < 3 || tick == 7 || tick == 8) ? arm_command_t::SOURCE_WAIT : arm_command_t::SOURCE_SLOW;
      command.action_dim = 7;
      command.action.assign(7, 0.0f);
      log.Write(ems::channels::kArmCommand, command);
    }
  }
  RewardConfig reward;
  reward.slow_call_cost = 0.05;
  reward.idle_tick_cost = 0.02;
  const LogTransitions read = ReadLogTransitions(log_path, "run", reward);
  ASSERT_EQ(read.episodes.size(), 1u);
  const std::vector<Transition>& t = read.episodes[0].transitions;
  ASSERT_EQ(t.size(), 3u);
  EXPECT_NEAR(t[0].reward, 0.5 - 0.05 - 3 * 0.02, 1e-9);
  EXPECT_NEAR(t[1].reward, 0.2, 1e-9);
  EXPECT_NEAR(t[2].reward, 0.3 - 0.05 - 2 * 0.02, 1e-9);
}

// 1500 episodes: the episode list attribute is ~150 KB, past HDF5's 64 KiB limit for an
// attribute in compact storage (the Stage III behaviour data hit it at ~600 episodes).
TEST(LogTransitions, AFileOfManyEpisodesKeepsEveryEpisodesRecord) {
  std::vector<TransitionEpisode> episodes(1500);
  for (size_t e = 0; e < episodes.size(); ++e) {
    TransitionEpisode& episode = episodes[e];
    episode.run = "data/stage3/stage3_random/round0_set" + std::to_string(e % 2);
    episode.episode_id = static_cast<int64_t>(e) + 1;
    episode.task = "red_cube_from_plate_to_basket";
    episode.seed = 20000 + static_cast<int64_t>(e);
    episode.success = e % 3 != 0;
    episode.reason = episode.success ? "success" : "timeout";
    episode.steps = 40;
    Transition t;
    t.state = Vector::Constant(kSwitcherStateDim, 0.25);
    t.next_state = t.state;
    t.action = static_cast<int>(e % 2);
    t.reward = 1.0;
    t.steps = 40;
    t.done = true;
    episode.transitions = {t};
    episode.ticks = {0};
  }
  const std::string path = ems::testing::TempPath("rl_transitions_many.h5");
  WriteD4rlHdf5(path, episodes, RewardConfig());
  const D4rlData back = ReadD4rlHdf5(path);
  ASSERT_EQ(back.transitions.size(), 1500u);
  ASSERT_EQ(back.episodes.size(), 1500u);
  EXPECT_EQ(back.episodes[1499]["seed"], 21499);
  EXPECT_EQ(back.episodes[1499]["run"], "data/stage3/stage3_random/round0_set1");
  EXPECT_EQ(back.transitions[1499].action, 1);
}

TEST(LogTransitions, ReadingAnotherFileIsAnErrorNamingIt) {
  const std::string path = ems::testing::TempPath("not_transitions.h5");
  { H5::H5File file(path, H5F_ACC_TRUNC); }
  try {
    ReadD4rlHdf5(path);
    FAIL();
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(path), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace ems::learning::rl
