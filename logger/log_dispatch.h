#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include "lcmtypes/finite.h"
#include "lcmtypes/wire_check.h"
#include "logger/lcm_log_reader.h"

namespace ems::logger {

// What one pass over a log met: where reading stopped (summary), and the events it
// could not use, by channel. Nothing here is fatal: a log is used as far as it goes.
struct DispatchReport {
  LcmLogReader::Summary summary;
  std::map<std::string, int64_t> unknown_channels;  // no handler and not ignored: skipped
  std::map<std::string, int64_t> undecodable;       // decode failed: another message version or corrupt
  std::map<std::string, int64_t> rejected;          // decoded, but the handler refused the content

  int64_t TotalUnknown() const;
  int64_t TotalUndecodable() const;
  int64_t TotalRejected() const;
};

// One pass over an LCM log with a typed handler per channel, so every offline tool
// decodes the rig's messages the same way. Events on a channel with no handler are
// counted as unknown unless the channel was declared with Ignore() (known, not needed).
// A handler throws std::invalid_argument to reject a message (counted, not fatal).
class LogDispatcher {
 public:
  // Handler: void(const Message&, const lcm::LogEvent&).
  template <typename Message, typename Handler>
  void On(const std::string& channel, Handler handler) {
    handlers_[channel] = [handler](const lcm::LogEvent& event) {
      Message message;
      // A corrupted log must not crash the reader: lengths are checked before decoding.
      if (!lcmtypes::WireLengthsFit(Message::getTypeName(), static_cast<const uint8_t*>(event.data),
                                    static_cast<size_t>(std::max<int32_t>(0, event.datalen))) ||
          message.decode(event.data, 0, event.datalen) < 0 || !lcmtypes::MessageFinite(message)) {
        return false;  // undecodable, or a NaN state or action no rig process acted on
      }
      handler(message, event);
      return true;
    };
  }
  void Ignore(const std::string& channel) { ignored_.insert(channel); }

  // Called after every event with the offset reached and the file size (bytes).
  using Progress = std::function<void(int64_t bytes_read, int64_t file_bytes)>;
  DispatchReport Run(LcmLogReader& reader, const Progress& progress = {}) const;
  DispatchReport Run(const std::string& log_path, const Progress& progress = {}) const;

 private:
  // Returns false when the event does not decode.
  std::map<std::string, std::function<bool(const lcm::LogEvent&)>> handlers_;
  std::set<std::string> ignored_;
};

}  // namespace ems::logger
