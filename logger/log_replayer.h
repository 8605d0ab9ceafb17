#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "logger/lcm_log_reader.h"
#include "logger/log_dispatch.h"

namespace ems::logger {

struct ReplayOptions {
  double speed = 1.0;              // x original rate (log timestamps); 0 = as fast as possible
  std::set<std::string> channels;  // only these channels (empty: all but LCM_SELF_TEST)
};

struct ReplayReport {
  LcmLogReader::Summary summary;             // where reading stopped
  std::map<std::string, int64_t> published;  // events re-published, by channel
  int64_t failed = 0;                        // lcm publish() errors
};

// Re-publishes a log's events on `lcm`, in log order, byte for byte, spaced by the
// logged receive times divided by `speed` (none at speed 0). Deterministic in content
// and order; stops at the end of the readable part of a truncated log.
ReplayReport ReplayLog(LcmLogReader& reader, lcm::LCM& lcm, const ReplayOptions& options,
                       const LogDispatcher::Progress& progress = {});

}  // namespace ems::logger
