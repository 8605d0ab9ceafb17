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

// Issue 17, defect 7: corrupted logs are read past the damage, and say so.
void Corrupt(const std::string& path, int64_t offset, uint8_t value) {
  std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
  file.seekp(offset);
  file.put(static_cast<char>(value));
}

TEST(LcmLogReader, ResynchronisesOnTheNextEventAfterADamagedHeader) {
  const std::string path = TempPath("damaged.lcm");
  WriteLog(path, 12);
  const int64_t event_bytes = static_cast<int64_t>(std::filesystem::file_size(path)) / 12;
  Corrupt(path, 4 * event_bytes, 0x00);  // the sync word of event 4
  LcmLogReader reader(path);
  std::vector<int64_t> numbers;
  while (const lcm::LogEvent* event = reader.Next()) numbers.push_back(event->eventnum);
  EXPECT_EQ(numbers, (std::vector<int64_t>{0, 1, 2, 3, 5, 6, 7, 8, 9, 10, 11}));
  EXPECT_FALSE(reader.summary().complete);
  EXPECT_EQ(reader.summary().skipped_bytes, event_bytes);
  EXPECT_EQ(reader.summary().resyncs, 1);
  EXPECT_EQ(reader.summary().first_skip_offset, 4 * event_bytes);
  EXPECT_EQ(reader.summary().bytes_read, reader.summary().file_bytes);
  // A length field damaged to overrun the file is skipped the same way.
  WriteLog(path, 12);
  Corrupt(path, 2 * event_bytes + 24, 0x7f);  // event 2's data length
  LcmLogReader overrun(path);
  int count = 0;
  while (overrun.Next() != nullptr) ++count;
  EXPECT_EQ(count, 11);
  EXPECT_EQ(overrun.summary().resyncs, 1);
}

TEST(LcmLogReader, RandomBytesAndAPartialHeaderAreNotCalledComplete) {
  const std::string noise = TempPath("noise.lcm");
  {
    std::ofstream out(noise, std::ios::binary);
    for (int i = 0; i < 5000; ++i) out.put(static_cast<char>((i * 7919 + 13) % 251));
  }
  LcmLogReader reader(noise);
  EXPECT_EQ(reader.Next(), nullptr);
  EXPECT_FALSE(reader.summary().complete);
  EXPECT_EQ(reader.summary().events, 0);
  EXPECT_EQ(reader.summary().skipped_bytes, 5000);
  const std::string partial = TempPath("partial.lcm");
  WriteLog(partial, 3);
  {
    std::ofstream out(partial, std::ios::binary | std::ios::app);
    out.put(static_cast<char>(0xED));
    out.put(static_cast<char>(0xA1));  // two bytes of a next header
  }
  LcmLogReader cut(partial);
  int count = 0;
  while (cut.Next() != nullptr) ++count;
  EXPECT_EQ(count, 3);
  EXPECT_FALSE(cut.summary().complete);
  EXPECT_EQ(cut.summary().skipped_bytes, 0);  // left at the end, not skipped
  EXPECT_EQ(cut.summary().file_bytes - cut.summary().bytes_read, 2);
}

}  // namespace
}  // namespace ems::logger
