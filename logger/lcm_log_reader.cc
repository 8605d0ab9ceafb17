#include "logger/lcm_log_reader.h"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace ems::logger {

LcmLogReader::LcmLogReader(const std::string& path) : path_(path) {
  std::error_code error;
  const auto size = std::filesystem::file_size(path, error);
  if (error) throw std::runtime_error("cannot read LCM log '" + path + "': " + error.message());
  log_ = std::make_unique<lcm::LogFile>(path, "r");
  if (!log_->good()) throw std::runtime_error("cannot open LCM log '" + path + "'");
  summary_.file_bytes = static_cast<int64_t>(size);
}

const lcm::LogEvent* LcmLogReader::Next() {
  if (finished_) return nullptr;
  const lcm::LogEvent* event = log_->readNextEvent();
  if (event == nullptr) {
    finished_ = true;
    summary_.complete = summary_.bytes_read == summary_.file_bytes;
    return nullptr;
  }
  // ftell after a complete event is where the next one starts: the readable prefix.
  summary_.bytes_read = std::ftell(log_->getFilePtr());
  ++summary_.events;
  ++summary_.events_per_channel[event->channel];
  return event;
}

}  // namespace ems::logger
