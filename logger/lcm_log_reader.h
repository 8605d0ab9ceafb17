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
// A run's log: given a file named log.lcm, the reader also reads the bus logs beside it
// (log.<CHANNEL>.lcm, one per channel on a bus of its own; lcmtypes/buses.h) and merges
// all of them into one stream in receive-time order (ties: log.lcm first), so every
// reader of a run sees every channel whichever buses the run used.
// A respawned logger writes a new part (log.part<k>.lcm; a bus's: log.<CHANNEL>.part<k>.lcm);
// what the killed one had not flushed, and what came during the respawn, is in no part.
// When the run had mirror loggers (log.mirror: true: mirror/log.lcm with its own parts,
// and mirror/log.<CHANNEL>.lcm of the buses that have one), each such gap between
// part k's last event and part k+1's first is filled from the mirror: the mirror's
// events after the one equal (channel and bytes) to part k's last, up to the one equal
// to part k+1's first; where the mirror lacks either end, its events strictly between
// the two receive times. Nothing is then read twice, and the summary counts the
// events filled (filled_from_mirror).
class LcmLogReader {
 public:
  struct Summary {
    int64_t events = 0;              // complete events read
    int64_t file_bytes = 0;          // size of the file(s)
    int64_t bytes_read = 0;          // offset after the last complete event (summed over files)
    bool complete = true;            // false when anything was skipped or left after the last event
    int64_t skipped_bytes = 0;       // bytes passed over to resynchronise after corruption
    int64_t resyncs = 0;             // corrupted stretches skipped
    int64_t first_skip_offset = -1;  // where the first one started (-1: none), in the first damaged file
    std::map<std::string, int64_t> events_per_channel;
    int64_t filled_from_mirror = 0;  // events of a respawn gap read from mirror/log.lcm
  };

  // Throws std::runtime_error naming the file when it (or a bus log beside it) cannot be opened.
  explicit LcmLogReader(const std::string& path);
  ~LcmLogReader();

  // The next complete event, or nullptr at the end of the readable part of the log.
  // The pointer is valid until the next call.
  const lcm::LogEvent* Next();

  // Summed over the files read (one unless the run had buses).
  const Summary& summary() const;
  const std::string& path() const { return path_; }
  // Every file read: `path` first, then the bus logs in name order.
  std::vector<std::string> files() const;

 private:
  class File;
  // An event with its own bytes; a copy points at its own copy of them.
  struct OwnedEvent {
    lcm::LogEvent event{};
    std::vector<uint8_t> bytes;
    OwnedEvent() = default;
    explicit OwnedEvent(const lcm::LogEvent& source)
        : event(source),
          bytes(static_cast<const uint8_t*>(source.data), static_cast<const uint8_t*>(source.data) + source.datalen) {
      event.data = bytes.data();
    }
    OwnedEvent(const OwnedEvent& other) : event(other.event), bytes(other.bytes) { event.data = bytes.data(); }
    OwnedEvent(OwnedEvent&& other) noexcept : event(other.event), bytes(std::move(other.bytes)) {
      event.data = bytes.data();
    }
    OwnedEvent& operator=(OwnedEvent other) noexcept {
      event = other.event;
      bytes = std::move(other.bytes);
      event.data = bytes.data();
      return *this;
    }
  };
  // Fills the gaps between `parts` (one log's files, in order) from `mirror` (its mirror
  // logger's files, in order).
  void FillGapsFromMirror(const std::vector<std::string>& parts, const std::vector<std::string>& mirror);

  std::string path_;
  std::vector<OwnedEvent> filled_;  // gap events from the mirror, in order; read as one more file
  size_t filled_next_ = 0;
  std::vector<std::unique_ptr<File>> files_;
  std::vector<const lcm::LogEvent*> heads_;  // each file's next event (null: that file has ended)
  int returned_ = -1;                        // the file whose head the last Next() returned
  mutable Summary summary_;
};

}  // namespace ems::logger
