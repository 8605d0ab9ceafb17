#include "logger/lcm_log_reader.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

namespace ems::logger {

namespace {

constexpr uint32_t kSyncWord = 0xEDA1DA01;
constexpr int64_t kHeaderBytes = 4 + 8 + 8 + 4 + 4;
constexpr int32_t kMaxChannelBytes = 256;  // LCM channel names are far shorter

uint64_t BigEndian(const uint8_t* bytes, int n) {
  uint64_t value = 0;
  for (int k = 0; k < n; ++k) value = (value << 8) | bytes[k];
  return value;
}

}  // namespace

LcmLogReader::LcmLogReader(const std::string& path) : path_(path) {
  std::error_code error;
  const auto size = std::filesystem::file_size(path, error);
  if (error) throw std::runtime_error("cannot read LCM log '" + path + "': " + error.message());
  file_.reset(std::fopen(path.c_str(), "rb"));
  if (!file_) throw std::runtime_error("cannot open LCM log '" + path + "'");
  summary_.file_bytes = static_cast<int64_t>(size);
}

bool LcmLogReader::ReadHeader(int64_t offset, Header* header, bool* overruns) {
  *overruns = false;
  if (summary_.file_bytes - offset < kHeaderBytes) {
    *overruns = true;  // a header cut short by the end of the file
    return false;
  }
  uint8_t bytes[kHeaderBytes];
  // Reading on from where the last event ended needs no seek (which would drop stdio's buffer).
  if (ftello(file_.get()) != offset && fseeko(file_.get(), offset, SEEK_SET) != 0) return false;
  if (std::fread(bytes, 1, kHeaderBytes, file_.get()) != kHeaderBytes) return false;
  if (BigEndian(bytes, 4) != kSyncWord) return false;
  header->event_number = static_cast<int64_t>(BigEndian(bytes + 4, 8));
  header->timestamp = static_cast<int64_t>(BigEndian(bytes + 12, 8));
  header->channel_bytes = static_cast<int32_t>(BigEndian(bytes + 20, 4));
  header->data_bytes = static_cast<int32_t>(BigEndian(bytes + 24, 4));
  if (header->channel_bytes < 1 || header->channel_bytes > kMaxChannelBytes || header->data_bytes < 0) return false;
  if (offset + kHeaderBytes + header->channel_bytes + header->data_bytes > summary_.file_bytes) {
    *overruns = true;
    return false;
  }
  return true;
}

void LcmLogReader::Finish(bool complete) {
  finished_ = true;
  summary_.complete = complete && summary_.skipped_bytes == 0;
}

const lcm::LogEvent* LcmLogReader::Next() {
  while (!finished_) {
    if (offset_ >= summary_.file_bytes) {
      Finish(true);
      break;
    }
    Header header;
    bool overruns = false;
    if (ReadHeader(offset_, &header, &overruns)) {
      channel_.resize(static_cast<size_t>(header.channel_bytes));
      data_.resize(static_cast<size_t>(header.data_bytes));
      const bool printable = std::fread(channel_.data(), 1, channel_.size(), file_.get()) == channel_.size() &&
                             std::all_of(channel_.begin(), channel_.end(),
                                         [](char c) { return std::isprint(static_cast<unsigned char>(c)); });
      if (printable && std::fread(data_.data(), 1, data_.size(), file_.get()) == data_.size()) {
        offset_ += kHeaderBytes + header.channel_bytes + header.data_bytes;
        summary_.bytes_read = offset_;
        ++summary_.events;
        ++summary_.events_per_channel[channel_];
        event_.eventnum = header.event_number;
        event_.timestamp = header.timestamp;
        event_.channel = channel_;
        event_.datalen = header.data_bytes;
        event_.data = data_.data();
        return &event_;
      }
    }
    // Not an event here: scan for the next sync word that starts a well-formed event.
    int64_t next = -1;
    std::vector<uint8_t> window(1 << 16);
    for (int64_t at = offset_ + 1; at + 4 <= summary_.file_bytes && next < 0;) {
      if (fseeko(file_.get(), at, SEEK_SET) != 0) break;
      const size_t got = std::fread(window.data(), 1, window.size(), file_.get());
      if (got < 4) break;
      for (size_t k = 0; k + 4 <= got; ++k) {
        if (BigEndian(window.data() + k, 4) != kSyncWord) continue;
        Header candidate;
        bool candidate_overruns = false;
        if (ReadHeader(at + static_cast<int64_t>(k), &candidate, &candidate_overruns)) {
          next = at + static_cast<int64_t>(k);
          break;
        }
      }
      at += static_cast<int64_t>(got) - 3;  // sync words across the window's edge
    }
    if (next < 0) {
      // Nothing readable follows: a last event cut short (its own header is sound) or
      // damage to the end of the file.
      if (!overruns) {
        summary_.skipped_bytes += summary_.file_bytes - offset_;
        ++summary_.resyncs;
        if (summary_.first_skip_offset < 0) summary_.first_skip_offset = offset_;
      }
      Finish(false);
      break;
    }
    summary_.skipped_bytes += next - offset_;
    ++summary_.resyncs;
    if (summary_.first_skip_offset < 0) summary_.first_skip_offset = offset_;
    offset_ = next;
  }
  return nullptr;
}

}  // namespace ems::logger
