#include "analysis/rerender.h"

#include <gtest/gtest.h>

#include "analysis/run_log.h"
#include "ems/arm_command_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/task_t.hpp"
#include "lcmtypes/channels.h"
#include "sim/task.h"
#include "sim/world.h"
#include "tests/logger/test_log_writer.h"
#include "tests/test_temp.h"

namespace ems::analysis {
namespace {

const std::string kRealLog = std::string(EMS_SOURCE_DIR) + "/tests/fixtures/expert_fixed_lockstep/log.lcm";

TEST(RerenderEpisode, RendersEveryExecutedTickFromTheLoggedSimState) {
  const logger::EpisodeRecordLog episode = RerenderEpisode(kRealLog, 1);
  EXPECT_EQ(episode.task, "red_cube_on_plate");
  ASSERT_TRUE(episode.ended);
  EXPECT_EQ(episode.steps, 49);
  ASSERT_EQ(episode.ticks.size(), 49u);
  EXPECT_TRUE(episode.incomplete_ticks.empty());
  const RunLog log = ReadRunLog(kRealLog);
  for (const logger::TickRecord& tick : episode.ticks) {
    ASSERT_EQ(tick.views_rgb.size(), 2u);
    EXPECT_EQ(tick.image_width, 128);
    EXPECT_EQ(tick.views_rgb[0].size(), 128u * 128u * 3u);
    EXPECT_EQ(tick.action_source, log.episodes[0].commands.at(tick.tick).source);
  }
  // The arm moves: the wrist view of the last tick is not the first one's.
  EXPECT_NE(episode.ticks.front().views_rgb[1], episode.ticks.back().views_rgb[1]);
}

// A two-arm episode renders from its own cameras (agentview and both wrists), and each
// tick keeps both arms' 14 action entries.
TEST(RerenderEpisode, ATwoArmEpisodeRendersItsThreeCamerasAndKeepsBothArmsActions) {
  const std::string path = ems::testing::TempPath("rerender_two_arms.lcm");
  const sim::TaskSpec& task = sim::FindTask("stack_bowls_two");
  const sim::World world(task);
  {
    ems::testing::TestLogWriter log(path);
    task_t start{};
    start.episode_id = 1;
    start.suite = task.suite;
    start.task_name = task.name;
    start.instruction = task.instruction;
    log.Write(channels::kTask, start);
    for (int t = 0; t < 3; ++t) {
      sim_state_t state{};
      state.episode_id = 1;
      state.tick = t;
      state.nq = world.model().nq;
      state.qpos.assign(world.model().qpos0, world.model().qpos0 + world.model().nq);
      state.nv = world.model().nv;
      state.qvel.assign(world.model().nv, 0.0);
      log.Write(channels::kSimState, state);
      arm_command_t command{};
      command.episode_id = 1;
      command.tick = t;
      command.source = arm_command_t::SOURCE_SLOW;
      command.action_dim = 14;
      for (int k = 0; k < 14; ++k) command.action.push_back(0.01f * k + t);
      log.Write(channels::kArmCommand, command);
    }
    episode_t end{};
    end.episode_id = 1;
    end.event = episode_t::EVENT_END;
    end.steps = 3;
    log.Write(channels::kEpisode, end);
  }
  const logger::EpisodeRecordLog episode = RerenderEpisode(path, 1);
  ASSERT_EQ(episode.ticks.size(), 3u);
  EXPECT_TRUE(episode.incomplete_ticks.empty());
  const logger::TickRecord& last = episode.ticks.back();
  EXPECT_EQ(last.view_names, sim::TaskCameras(task));
  ASSERT_EQ(last.views_rgb.size(), 3u);
  ASSERT_EQ(last.num_arms(), 2);
  EXPECT_FLOAT_EQ(last.action[0], 2.0f);
  EXPECT_FLOAT_EQ(last.further_arms[0].action[0], 2.07f);
  EXPECT_FLOAT_EQ(last.further_arms[0].action[6], 2.13f);
}

TEST(RerenderEpisode, LogWithoutSimStateIsAClearError) {
  const std::string synthetic = std::string(EMS_SOURCE_DIR) + "/tests/fixtures/analysis_run/log.lcm";
  try {
    RerenderEpisode(synthetic, 1);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("no SIM_STATE"), std::string::npos);
  }
}

}  // namespace
}  // namespace ems::analysis
