#include "analysis/episode_video.h"

#include <unistd.h>

#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/videoio.hpp>
#include "tests/test_temp.h"

namespace ems::analysis {
namespace {

const std::string kFixtureLog = std::string(EMS_SOURCE_DIR) + "/tests/fixtures/analysis_run/log.lcm";

logger::EpisodeRecordLog FirstEpisode() {
  logger::ReadEpisodesOptions options;
  options.only_episode_id = 1;
  logger::EpisodeLog log = logger::ReadEpisodes(kFixtureLog, options);
  EXPECT_EQ(log.episodes.size(), 1u);
  return log.episodes.at(0);
}

TEST(ComposeFrame, FramesTheViewsInTheProducingSystemsColour) {
  const logger::EpisodeRecordLog episode = FirstEpisode();
  ASSERT_EQ(episode.ticks.size(), 14u);
  VideoOptions options;
  options.scale = 2;
  options.border_px = 4;
  const Frame slow = ComposeFrame(episode.ticks[0], "", options);
  EXPECT_EQ(slow.width, 2 * 16 + 8);
  EXPECT_EQ(slow.height, 16 + 8 + 26);
  const unsigned char orange[3] = {0xf0, 0x8c, 0x00};
  EXPECT_TRUE(std::equal(orange, orange + 3, slow.rgb.begin()));  // top-left corner
  // Inside the first view: the logged pixel, scaled by nearest neighbour.
  const size_t inside = (4 * slow.width + 4) * 3;
  EXPECT_EQ(slow.rgb[inside], episode.ticks[0].views_rgb[0][0]);
  const Frame fused = ComposeFrame(episode.ticks[5], "", options);
  EXPECT_EQ(fused.rgb[0], 0x7b);
  const Frame fast = ComposeFrame(episode.ticks[6], "", options);
  EXPECT_EQ(fast.rgb[1], 0x9d);
}

TEST(WriteEpisodeVideo, WritesAnMp4OpenCvReadsBack) {
  const logger::EpisodeRecordLog episode = FirstEpisode();
  const std::filesystem::path dir = std::filesystem::path(ems::testing::TempPath("video"));
  std::filesystem::create_directories(dir);
  VideoOptions options;
  options.scale = 4;
  const VideoResult result =
      WriteEpisodeVideo(episode, (dir / "episode.mp4").string(), options, (dir / "frame.png").string(), 0);
  EXPECT_EQ(result.frames, 14);
  EXPECT_TRUE(std::filesystem::exists(dir / "frame.png"));
  cv::VideoCapture capture((dir / "episode.mp4").string());
  ASSERT_TRUE(capture.isOpened());
  int frames = 0;
  cv::Mat frame;
  std::vector<cv::Vec3b> corners;
  while (capture.read(frame)) {
    EXPECT_EQ(frame.cols, result.width);
    corners.push_back(frame.at<cv::Vec3b>(2, 2));
    ++frames;
  }
  EXPECT_EQ(frames, 14);
  ASSERT_EQ(corners.size(), 14u);
  // BGR after lossy coding: orange (slow) first, green at the fast ticks.
  EXPECT_GT(corners[0][2], 180);
  EXPECT_LT(corners[0][0], 60);
  EXPECT_GT(corners[7][1], 120);
  EXPECT_LT(corners[7][2], 90);
  std::filesystem::remove_all(dir);
}

TEST(WriteEpisodeVideo, UnknownFourccIsAClearError) {
  VideoOptions options;
  options.fourcc = "toolong";
  EXPECT_THROW(WriteEpisodeVideo(FirstEpisode(), "/tmp/never.mp4", options), std::runtime_error);
}

}  // namespace
}  // namespace ems::analysis
