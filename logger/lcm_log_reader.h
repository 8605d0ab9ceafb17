#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include <lcm/lcm-cpp.hpp>

namespace ems::logger {

// Sequential reader of an LCM log file (lcm-logger's format) that survives truncated
// and corrupted files: reading stops at the first event that is not complete, and
// `Summary()` says where (byte offset) and how much of the file was not read.
//
// LogFile::readNextEvent() on a file that failed to open crashes LCM 1.3, so the
// constructor checks good() and throws std::runtime_error naming the file instead.
class LcmLogReader {
 public:
  struct Summary {
    int64_t events = 0;                      // complete events read
    int64_t file_bytes = 0;                  // size of the file
    int64_t bytes_read = 0;                  // offset after the last complete event
    bool complete = true;                    // false when bytes remain after the last event
    std::map<std::string, int64_t> events_per_channel;
  };

  explicit LcmLogReader(const std::string& path);

  // The next complete event, or nullptr at the end of the readable part of the log.
  // The pointer is valid until the next call.
  const lcm::LogEvent* Next();

  const Summary& summary() const { return summary_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::unique_ptr<lcm::LogFile> log_;
  Summary summary_;
  bool finished_ = false;
};

}  // namespace ems::logger
