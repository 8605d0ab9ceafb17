#include "logger/log_replayer.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>

#include <gtest/gtest.h>

#include "lcmtypes/channels.h"
#include "ems/task_t.hpp"
#include "logger/episode_log.h"
#include "logger/log_dispatch.h"
#include "tests/test_temp.h"

namespace ems::logger {
namespace {

const std::string kFixtureLog = std::string(EMS_SOURCE_DIR) + "/tests/fixtures/analysis_run/log.lcm";

struct Collector {
  std::map<std::string, int64_t> counts;
  std::vector<std::pair<std::string, std::vector<uint8_t>>> events;
  void Handle(const lcm::ReceiveBuffer* buffer, const std::string& channel) {
    ++counts[channel];
    const auto* data = static_cast<const uint8_t*>(buffer->data);
    events.emplace_back(channel, std::vector<uint8_t>(data, data + buffer->data_size));
  }
};

TEST(ReplayLog, RepublishesEveryEventInOrderByteForByte) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  Collector collector;
  lcm.subscribe(".*", &Collector::Handle, &collector)->setQueueCapacity(0);
  LcmLogReader reader(kFixtureLog);
  ReplayOptions options;
  options.speed = 0;
  const ReplayReport report = ReplayLog(reader, lcm, options);
  while (lcm.handleTimeout(0) > 0) {
  }
  EXPECT_EQ(report.failed, 0);
  EXPECT_TRUE(report.summary.complete);
  EXPECT_EQ(report.published.count("LCM_SELF_TEST"), 0u);
  EXPECT_EQ(collector.counts, report.published);
  // Same bytes, same order as the log (without the self test).
  LcmLogReader again(kFixtureLog);
  size_t i = 0;
  while (const lcm::LogEvent* event = again.Next()) {
    if (std::string(event->channel) == "LCM_SELF_TEST") continue;
    ASSERT_LT(i, collector.events.size());
    EXPECT_EQ(collector.events[i].first, event->channel);
    const auto* data = static_cast<const uint8_t*>(event->data);
    EXPECT_EQ(collector.events[i].second, std::vector<uint8_t>(data, data + event->datalen));
    ++i;
  }
  EXPECT_EQ(i, collector.events.size());
}

TEST(ReplayLog, ChannelFilterAndSpeed) {
  const std::string path = ems::testing::TempPath("speed");
  {
    lcm::LogFile log(path, "w");
    uint8_t byte = 7;
    for (int i = 0; i < 3; ++i) {
      lcm::LogEvent event;
      event.eventnum = i;
      event.timestamp = 1'000'000 + i * 100'000;  // 0.1 s apart
      event.channel = i == 1 ? "OTHER" : "A";
      event.datalen = 1;
      event.data = &byte;
      ASSERT_EQ(log.writeEvent(&event), 0);
    }
  }
  lcm::LCM lcm("memq://");
  Collector collector;
  lcm.subscribe(".*", &Collector::Handle, &collector)->setQueueCapacity(0);
  LcmLogReader reader(path);
  ReplayOptions options;
  options.speed = 2.0;  // 0.2 s of log in 0.1 s
  options.channels = {"A"};
  const auto start = std::chrono::steady_clock::now();
  const ReplayReport report = ReplayLog(reader, lcm, options);
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  while (lcm.handleTimeout(0) > 0) {
  }
  EXPECT_EQ(report.published.at("A"), 2);
  EXPECT_EQ(report.published.count("OTHER"), 0u);
  EXPECT_EQ(collector.counts.at("A"), 2);
  EXPECT_GE(elapsed_s, 0.099);
  EXPECT_LT(elapsed_s, 2.0);
  std::filesystem::remove(path);
}

TEST(LogDispatcher, CountsUnknownUndecodableAndRejectedEvents) {
  LogDispatcher dispatcher;
  int tasks = 0;
  dispatcher.On<task_t>(ems::channels::kTask, [&](const task_t& m, const lcm::LogEvent&) {
    if (m.episode_id == 2) throw std::invalid_argument("refused");
    ++tasks;
  });
  dispatcher.Ignore(ems::channels::kCameras);
  const DispatchReport report = dispatcher.Run(kFixtureLog);
  EXPECT_EQ(tasks, 2);
  EXPECT_EQ(report.rejected.at(ems::channels::kTask), 1);
  EXPECT_EQ(report.unknown_channels.count(ems::channels::kCameras), 0u);
  EXPECT_EQ(report.unknown_channels.at("MYSTERY_CHANNEL"), 3);
  EXPECT_GT(report.unknown_channels.at(ems::channels::kRobotState), 0);  // no handler here: unknown to this dispatcher
  EXPECT_TRUE(report.undecodable.empty());
}

TEST(ReadEpisodes, AssemblesTheFixturesEpisodesAndOneOnRequest) {
  const EpisodeLog all = ReadEpisodes(kFixtureLog);
  ASSERT_EQ(all.episodes.size(), 3u);
  EXPECT_EQ(all.episodes[0].ticks.size(), 14u);
  EXPECT_EQ(all.episodes[1].ticks.size(), 6u);
  EXPECT_EQ(all.episodes[1].ticks[4].action_source, 3);  // the HOLD tick
  EXPECT_EQ(all.episodes[2].ticks.size(), 10u);
  EXPECT_EQ(all.undecodable, 2);  // the other version of robot_state_t
  ReadEpisodesOptions options;
  options.only_episode_id = 3;
  const EpisodeLog one = ReadEpisodes(kFixtureLog, options);
  ASSERT_EQ(one.episodes.size(), 1u);
  EXPECT_EQ(one.episodes[0].task, "put_bowl_on_plate");
  EXPECT_EQ(one.episodes[0].ticks[0].image_width, 8);
}

}  // namespace
}  // namespace ems::logger
