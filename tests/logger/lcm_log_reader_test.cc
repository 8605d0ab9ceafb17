#include "logger/lcm_log_reader.h"

#include <filesystem>
#include <map>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include "lcmtypes/channels.h"
#include "tests/test_temp.h"

namespace ems::logger {
namespace {

std::string TempPath(const std::string& name) { return ems::testing::TempPath(name); }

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

// Issue 19: a run with CAMERAS on a bus of its own has log.lcm and log.CAMERAS.lcm; the
// reader of log.lcm reads both as one log in receive-time order, log.lcm first on ties,
// and sums their summaries (a damaged bus log is not called complete).
TEST(LcmLogReader, ReadsTheBusLogsBesideLogLcmInTimeOrder) {
  const std::filesystem::path dir = TempPath("bus_run");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto write = [](const std::filesystem::path& path, const std::string& channel,
                  const std::vector<int64_t>& timestamps) {
    lcm::LogFile log(path.string(), "w");
    ASSERT_TRUE(log.good());
    for (size_t i = 0; i < timestamps.size(); ++i) {
      std::vector<uint8_t> payload(20, static_cast<uint8_t>(timestamps[i] % 251));
      lcm::LogEvent event;
      event.eventnum = static_cast<int64_t>(i);
      event.timestamp = timestamps[i];
      event.channel = channel;
      event.datalen = static_cast<int32_t>(payload.size());
      event.data = payload.data();
      ASSERT_EQ(log.writeEvent(&event), 0);
    }
  };
  write(dir / "log.lcm", ems::channels::kSimState, {100, 300, 500, 700});
  write(dir / "log.CAMERAS.lcm", ems::channels::kCameras, {200, 300, 650});
  write(dir / "notes.lcm", "OTHER", {1});  // not a bus log: never read
  LcmLogReader reader((dir / "log.lcm").string());
  EXPECT_EQ(reader.files(), (std::vector<std::string>{(dir / "log.lcm").string(), (dir / "log.CAMERAS.lcm").string()}));
  std::vector<std::pair<int64_t, std::string>> order;
  while (const lcm::LogEvent* event = reader.Next()) {
    EXPECT_EQ(static_cast<const uint8_t*>(event->data)[19], static_cast<uint8_t>(event->timestamp % 251));
    order.emplace_back(event->timestamp, event->channel);
  }
  EXPECT_EQ(order, (std::vector<std::pair<int64_t, std::string>>{{100, ems::channels::kSimState},
                                                                 {200, ems::channels::kCameras},
                                                                 {300, ems::channels::kSimState},
                                                                 {300, ems::channels::kCameras},
                                                                 {500, ems::channels::kSimState},
                                                                 {650, ems::channels::kCameras},
                                                                 {700, ems::channels::kSimState}}));
  EXPECT_EQ(reader.Next(), nullptr);
  const auto& summary = reader.summary();
  EXPECT_EQ(summary.events, 7);
  EXPECT_TRUE(summary.complete);
  EXPECT_EQ(summary.events_per_channel.at(ems::channels::kCameras), 3);
  EXPECT_EQ(summary.events_per_channel.at(ems::channels::kSimState), 4);
  EXPECT_EQ(summary.file_bytes, static_cast<int64_t>(std::filesystem::file_size(dir / "log.lcm") +
                                                     std::filesystem::file_size(dir / "log.CAMERAS.lcm")));
  EXPECT_EQ(summary.bytes_read, summary.file_bytes);

  // A truncated bus log: its last event is lost, the rest still merges, and the whole is incomplete.
  std::filesystem::resize_file(dir / "log.CAMERAS.lcm", std::filesystem::file_size(dir / "log.CAMERAS.lcm") - 5);
  LcmLogReader damaged((dir / "log.lcm").string());
  int events = 0;
  while (damaged.Next() != nullptr) ++events;
  EXPECT_EQ(events, 6);
  EXPECT_FALSE(damaged.summary().complete);
  EXPECT_EQ(damaged.summary().events_per_channel.at(ems::channels::kCameras), 2);

  // Any other file name is read alone.
  std::filesystem::copy_file(dir / "log.lcm", dir / "copy.lcm");
  LcmLogReader alone((dir / "copy.lcm").string());
  EXPECT_EQ(alone.files().size(), 1u);
  std::filesystem::remove_all(dir);
}

// Events of the rig's stream by index on `channel` (SIM_STATE unless said), the payload says which.
void WriteStream(const std::filesystem::path& path, const std::vector<int>& indices, int64_t stamp_offset,
                 const char* channel = ems::channels::kSimState) {
  lcm::LogFile log(path.string(), "w");
  ASSERT_TRUE(log.good());
  for (size_t i = 0; i < indices.size(); ++i) {
    std::vector<uint8_t> payload(16, static_cast<uint8_t>(indices[i]));
    lcm::LogEvent event;
    event.eventnum = static_cast<int64_t>(i);
    event.timestamp = 100 * indices[i] + stamp_offset;
    event.channel = channel;
    event.datalen = static_cast<int32_t>(payload.size());
    event.data = payload.data();
    ASSERT_EQ(log.writeEvent(&event), 0);
  }
}

// The stream indices a run's log reads as, and how many came from the mirror.
std::pair<std::vector<int>, int64_t> ReadStream(const std::filesystem::path& dir) {
  LcmLogReader reader((dir / "log.lcm").string());
  std::vector<int> indices;
  while (const lcm::LogEvent* event = reader.Next()) indices.push_back(static_cast<const uint8_t*>(event->data)[0]);
  return {indices, reader.summary().filled_from_mirror};
}

// A logger killed after event 3 and respawned before event 7 (log.lcm, log.part1.lcm):
// the mirror's copies of 4-6 fill the gap, matched by content at both ends although the
// mirror stamps every event 3 us later; nothing is read twice.
TEST(LcmLogReader, ARespawnGapIsFilledFromTheMirrorOnce) {
  const std::filesystem::path dir = TempPath("mirror_run");
  std::filesystem::create_directories(dir / "mirror");
  WriteStream(dir / "log.lcm", {0, 1, 2, 3}, 0);
  WriteStream(dir / "log.part1.lcm", {7, 8, 9}, 0);
  EXPECT_EQ(ReadStream(dir), (std::pair<std::vector<int>, int64_t>{{0, 1, 2, 3, 7, 8, 9}, 0}));  // no mirror yet
  WriteStream(dir / "mirror" / "log.lcm", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 3);
  EXPECT_EQ(ReadStream(dir), (std::pair<std::vector<int>, int64_t>{{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 3}));
  LcmLogReader reader((dir / "log.lcm").string());
  while (reader.Next() != nullptr) {
  }
  EXPECT_EQ(reader.summary().events, 10);
  EXPECT_EQ(reader.summary().events_per_channel.at(ems::channels::kSimState), 10);
  // A mirror that lacks both ends of the gap (its own datagrams lost there): what it
  // stamped strictly inside the gap, nothing else.
  WriteStream(dir / "mirror" / "log.lcm", {0, 1, 2, 4, 5, 6, 8, 9}, 3);
  EXPECT_EQ(ReadStream(dir), (std::pair<std::vector<int>, int64_t>{{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 3}));
  // One that lost an event inside the gap too: the rest of the gap, and no more.
  WriteStream(dir / "mirror" / "log.lcm", {0, 1, 2, 3, 4, 6, 7, 8, 9}, 3);
  EXPECT_EQ(ReadStream(dir), (std::pair<std::vector<int>, int64_t>{{0, 1, 2, 3, 4, 6, 7, 8, 9}, 2}));
  // A mirror that stamps 150 us earlier than the main logger: its copies of 4-6 would sort
  // before 3 by their own stamps; they are stamped inside the gap and read in place.
  WriteStream(dir / "mirror" / "log.lcm", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, -150);
  EXPECT_EQ(ReadStream(dir), (std::pair<std::vector<int>, int64_t>{{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 3}));
  // Two respawns: both gaps.
  WriteStream(dir / "log.part1.lcm", {6, 7}, 0);
  WriteStream(dir / "log.part2.lcm", {9}, 0);
  WriteStream(dir / "mirror" / "log.lcm", {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 3);
  EXPECT_EQ(ReadStream(dir), (std::pair<std::vector<int>, int64_t>{{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 3}));
}

// The stream indices of each channel a run's log reads as.
std::map<std::string, std::vector<int>> ReadChannels(const std::filesystem::path& dir, int64_t* filled) {
  LcmLogReader reader((dir / "log.lcm").string());
  std::map<std::string, std::vector<int>> indices;
  while (const lcm::LogEvent* event = reader.Next()) {
    indices[event->channel].push_back(static_cast<const uint8_t*>(event->data)[0]);
  }
  *filled = reader.summary().filled_from_mirror;
  return indices;
}

// lcm_buses: split: ARM_COMMAND on the main URL (log.lcm), SIM_STATE on a bus
// (log.SIM_STATE.lcm), each with a mirror (mirror/log.lcm, mirror/log.SIM_STATE.lcm).
// A respawned bus logger's gap (log.SIM_STATE.part1.lcm after it) is filled from the
// mirror with that bus's events only, and a main logger's gap with the main URL's only:
// every event once.
TEST(LcmLogReader, EachLogsRespawnGapIsFilledWithItsOwnChannelsFromTheMirrors) {
  const std::filesystem::path dir = TempPath("bus_mirror_run");
  std::filesystem::create_directories(dir / "mirror");
  const std::vector<int> all = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
  const char* command = ems::channels::kArmCommand;
  WriteStream(dir / "log.lcm", all, 50, command);
  WriteStream(dir / "log.SIM_STATE.lcm", {0, 1, 2, 3}, 0);
  WriteStream(dir / "log.SIM_STATE.part1.lcm", {7, 8, 9}, 0);
  WriteStream(dir / "mirror" / "log.lcm", all, 53, command);
  WriteStream(dir / "mirror" / "log.SIM_STATE.lcm", all, 3);
  int64_t filled = 0;
  auto read = ReadChannels(dir, &filled);
  EXPECT_EQ(read[ems::channels::kSimState], all);
  EXPECT_EQ(read[command], all);
  EXPECT_EQ(filled, 3);
  // The main log's gap instead: its own channel's 4-6 from the mirror, no SIM_STATE twice.
  WriteStream(dir / "log.SIM_STATE.lcm", all, 0);
  std::filesystem::remove(dir / "log.SIM_STATE.part1.lcm");
  WriteStream(dir / "log.lcm", {0, 1, 2, 3}, 50, command);
  WriteStream(dir / "log.part1.lcm", {7, 8, 9}, 50, command);
  read = ReadChannels(dir, &filled);
  EXPECT_EQ(read[ems::channels::kSimState], all);
  EXPECT_EQ(read[command], all);
  EXPECT_EQ(filled, 3);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ems::logger
