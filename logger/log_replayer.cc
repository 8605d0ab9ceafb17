#include "logger/log_replayer.h"

#include <chrono>
#include <thread>

namespace ems::logger {

ReplayReport ReplayLog(LcmLogReader& reader, lcm::LCM& lcm, const ReplayOptions& options,
                       const LogDispatcher::Progress& progress) {
  using Clock = std::chrono::steady_clock;
  ReplayReport report;
  const Clock::time_point wall_start = Clock::now();
  int64_t first_log_us = -1;
  while (const lcm::LogEvent* event = reader.Next()) {
    const bool selected =
        options.channels.empty() ? event->channel != "LCM_SELF_TEST" : options.channels.count(event->channel) > 0;
    if (selected) {
      if (first_log_us < 0) first_log_us = event->timestamp;
      if (options.speed > 0) {
        // Against the start, not the previous event: sleeps do not accumulate drift.
        const double offset_us = (event->timestamp - first_log_us) / options.speed;
        std::this_thread::sleep_until(wall_start + std::chrono::microseconds(static_cast<int64_t>(offset_us)));
      }
      if (lcm.publish(event->channel, event->data, static_cast<unsigned int>(event->datalen)) == 0) {
        ++report.published[event->channel];
      } else {
        ++report.failed;
      }
    }
    if (progress) progress(reader.summary().bytes_read, reader.summary().file_bytes);
  }
  report.summary = reader.summary();
  return report;
}

}  // namespace ems::logger
