#pragma once
// Writes LCM messages into a log file as lcm-logger would, for tests that need a log.

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace ems::testing {

class TestLogWriter {
 public:
  explicit TestLogWriter(const std::string& path) : log_(path, "w") {}
  template <typename Message>
  void Write(const std::string& channel, const Message& message) {
    std::vector<uint8_t> buffer(message.getEncodedSize());
    message.encode(buffer.data(), 0, static_cast<int>(buffer.size()));
    lcm::LogEvent event;
    event.eventnum = n_++;
    event.timestamp = 1000 * n_;
    event.channel = channel;
    event.datalen = static_cast<int32_t>(buffer.size());
    event.data = buffer.data();
    log_.writeEvent(&event);
  }

 private:
  lcm::LogFile log_;
  int64_t n_ = 0;
};

}  // namespace ems::testing
