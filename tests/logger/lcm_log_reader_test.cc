#include "logger/lcm_log_reader.h"

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "tests/test_temp.h"

namespace ems::logger {
namespace {

std::string TempPath(const std::string& name) {
  return ems::testing::TempPath(name);
}

// Writes `count` events of 100 bytes on channels A and B alternately.
void WriteLog(const std::string& path, int count) {
  lcm::LogFile log(path, "w");
  ASSERT_TRUE(log.good());
  std::vector<uint8_t> payload(100);
  for (int i = 0; i < count; ++i) {
    for (size_t k = 0; k < payload.size(); ++k) payload[k] = static_cast<uint8_t>(i + k);
    lcm::LogEvent event;
    event.eventnum = i;
    event.timestamp = 1000 * i;
    event.channel = i % 2 == 0 ? "A" : "B";
    event.datalen = static_cast<int32_t>(payload.size());
    event.data = payload.data();
    ASSERT_EQ(log.writeEvent(&event), 0);
  }
}

TEST(LcmLogReader, ReadsEveryEventOfACompleteLog) {
  const std::string path = TempPath("complete.lcm");
  WriteLog(path, 10);
  LcmLogReader reader(path);
  int count = 0;
  while (const lcm::LogEvent* event = reader.Next()) {
    EXPECT_EQ(event->timestamp, 1000 * count);
    EXPECT_EQ(static_cast<const uint8_t*>(event->data)[5], static_cast<uint8_t>(count + 5));
    ++count;
  }
  EXPECT_EQ(count, 10);
  EXPECT_TRUE(reader.summary().complete);
  EXPECT_EQ(reader.summary().bytes_read, reader.summary().file_bytes);
  EXPECT_EQ(reader.summary().events_per_channel.at("A"), 5);
  EXPECT_EQ(reader.Next(), nullptr);
  std::filesystem::remove(path);
}

TEST(LcmLogReader, StopsAtATruncatedEventAndSaysWhere) {
  const std::string path = TempPath("truncated.lcm");
  WriteLog(path, 10);
  const auto full = std::filesystem::file_size(path);
  const auto event_bytes = full / 10;  // every event has the same size here
  std::filesystem::resize_file(path, full - event_bytes / 2);
  LcmLogReader reader(path);
  int count = 0;
  while (reader.Next() != nullptr) ++count;
  EXPECT_EQ(count, 9);
  EXPECT_FALSE(reader.summary().complete);
  EXPECT_EQ(reader.summary().bytes_read, static_cast<int64_t>(9 * event_bytes));
  EXPECT_EQ(reader.summary().file_bytes, static_cast<int64_t>(full - event_bytes / 2));
  std::filesystem::remove(path);
}

TEST(LcmLogReader, MissingFileIsAClearError) {
  try {
    LcmLogReader reader("/nonexistent/run/log.lcm");
    FAIL();
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("/nonexistent/run/log.lcm"), std::string::npos);
  }
}

}  // namespace
}  // namespace ems::logger
