#include "logger/log_dispatch.h"

namespace ems::logger {

namespace {
int64_t Sum(const std::map<std::string, int64_t>& counts) {
  int64_t total = 0;
  for (const auto& [channel, count] : counts) total += count;
  return total;
}
}  // namespace

int64_t DispatchReport::TotalUnknown() const { return Sum(unknown_channels); }
int64_t DispatchReport::TotalUndecodable() const { return Sum(undecodable); }
int64_t DispatchReport::TotalRejected() const { return Sum(rejected); }

DispatchReport LogDispatcher::Run(LcmLogReader& reader, const Progress& progress) const {
  DispatchReport report;
  while (const lcm::LogEvent* event = reader.Next()) {
    const std::string& channel = event->channel;
    const auto handler = handlers_.find(channel);
    if (handler == handlers_.end()) {
      if (!ignored_.count(channel)) ++report.unknown_channels[channel];
    } else {
      try {
        if (!handler->second(*event)) ++report.undecodable[channel];
      } catch (const std::invalid_argument&) {
        ++report.rejected[channel];
      }
    }
    if (progress) progress(reader.summary().bytes_read, reader.summary().file_bytes);
  }
  report.summary = reader.summary();
  return report;
}

DispatchReport LogDispatcher::Run(const std::string& log_path, const Progress& progress) const {
  LcmLogReader reader(log_path);
  return Run(reader, progress);
}

}  // namespace ems::logger
