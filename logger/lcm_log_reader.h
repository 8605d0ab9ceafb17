#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

namespace ems::logger {

// Sequential reader of an LCM log file (lcm-logger's format: per event the sync word
// 0xEDA1DA01, event number, timestamp, channel and data lengths, channel, data; all
// big-endian) that survives truncated and corrupted files. A header that is not an
// event's (a damaged sync word or lengths) is skipped by scanning for the next sync
// word that starts a well-formed event, as ZeroCM's tolerant reader does; the bytes
// skipped are counted. A last event cut short ends the reading. `summary()` says how
// much was read, skipped and left.
class LcmLogReader {
 public:
  struct Summary {
    int64_t events = 0;                      // complete events read
    int64_t file_bytes = 0;                  // size of the file
    int64_t bytes_read = 0;                  // offset after the last complete event
    bool complete = true;                    // false when anything was skipped or left after the last event
    int64_t skipped_bytes = 0;               // bytes passed over to resynchronise after corruption
    int64_t resyncs = 0;                     // corrupted stretches skipped
    int64_t first_skip_offset = -1;          // where the first one started (-1: none)
    std::map<std::string, int64_t> events_per_channel;
  };

  // Throws std::runtime_error naming the file when it cannot be opened.
  explicit LcmLogReader(const std::string& path);

  // The next complete event, or nullptr at the end of the readable part of the log.
  // The pointer is valid until the next call.
  const lcm::LogEvent* Next();

  const Summary& summary() const { return summary_; }
  const std::string& path() const { return path_; }

 private:
  struct Header {
    int64_t event_number = 0, timestamp = 0;
    int32_t channel_bytes = 0, data_bytes = 0;
  };
  // The header at `offset` if it is an event's that ends inside the file.
  bool ReadHeader(int64_t offset, Header* header, bool* overruns);
  void Finish(bool complete);

  std::string path_;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_{nullptr, &std::fclose};
  Summary summary_;
  int64_t offset_ = 0;
  bool finished_ = false;
  std::string channel_;
  std::vector<uint8_t> data_;
  lcm::LogEvent event_{};
};

}  // namespace ems::logger
