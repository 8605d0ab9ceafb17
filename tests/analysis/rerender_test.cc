#include "analysis/rerender.h"

#include <gtest/gtest.h>

#include "analysis/run_log.h"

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
