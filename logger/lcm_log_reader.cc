#include "logger/lcm_log_reader.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <filesystem>
#include <optional>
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

// One log file, read tolerantly.
class LcmLogReader::File {
 public:
  explicit File(const std::string& path);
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

LcmLogReader::File::File(const std::string& path) : path_(path) {
  std::error_code error;
  const auto size = std::filesystem::file_size(path, error);
  if (error) throw std::runtime_error("cannot read LCM log '" + path + "': " + error.message());
  file_.reset(std::fopen(path.c_str(), "rb"));
  if (!file_) throw std::runtime_error("cannot open LCM log '" + path + "'");
  summary_.file_bytes = static_cast<int64_t>(size);
}

bool LcmLogReader::File::ReadHeader(int64_t offset, Header* header, bool* overruns) {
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

void LcmLogReader::File::Finish(bool complete) {
  finished_ = true;
  summary_.complete = complete && summary_.skipped_bytes == 0;
}

const lcm::LogEvent* LcmLogReader::File::Next() {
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

namespace {

bool SameEvent(const lcm::LogEvent& a, const lcm::LogEvent& b) {
  return a.channel == b.channel && a.datalen == b.datalen &&
         (a.datalen == 0 || std::memcmp(a.data, b.data, static_cast<size_t>(a.datalen)) == 0);
}

// A part number: 1-6 ASCII digits (a longer run is not a part number).
bool PartDigits(const std::string& text) {
  return !text.empty() && text.size() <= 6 &&
         std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Which log a file named log.*.lcm is part of, and which part: "log.lcm" and "log.part<k>.lcm"
// are parts 0 and k of the main log (family ""), "log.<CHANNEL>.lcm" part 0 of a bus's log,
// "log.<CHANNEL>.part<k>.lcm" (that bus's respawned logger) its part k.
std::pair<std::string, int> FamilyAndPart(const std::string& name) {
  if (name == "log.lcm") return {"", 0};
  const std::string middle = name.substr(4, name.size() - 8);  // between "log." and ".lcm"
  if (middle.rfind("part", 0) == 0 && PartDigits(middle.substr(4))) return {"", std::stoi(middle.substr(4))};
  const size_t dot = middle.rfind(".part");
  if (dot != std::string::npos && PartDigits(middle.substr(dot + 5))) {
    return {middle.substr(0, dot), std::stoi(middle.substr(dot + 5))};
  }
  return {middle, 0};
}

// The files log.*.lcm of `dir` by family, each family's parts in order.
std::map<std::string, std::vector<std::string>> LogFamilies(const std::filesystem::path& dir) {
  std::map<std::string, std::vector<std::pair<int, std::string>>> numbered;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir.empty() ? "." : dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.size() >= 7 && name.rfind("log.", 0) == 0 && name.compare(name.size() - 4, 4, ".lcm") == 0) {
      const auto [family, part] = FamilyAndPart(name);
      numbered[family].emplace_back(part, entry.path().string());
    }
  }
  std::map<std::string, std::vector<std::string>> families;
  for (auto& [family, parts] : numbered) {
    std::sort(parts.begin(), parts.end());
    for (const auto& part : parts) families[family].push_back(part.second);
  }
  return families;
}

}  // namespace

void LcmLogReader::FillGapsFromMirror(const std::vector<std::string>& parts, const std::vector<std::string>& mirror) {
  // Each gap: a copy of the last event before it and of the first after it.
  struct Gap {
    OwnedEvent last, first;
  };
  std::vector<Gap> gaps;
  std::optional<OwnedEvent> previous_last;
  for (const std::string& part : parts) {
    File file(part);
    std::optional<OwnedEvent> first, last;
    for (const lcm::LogEvent* event = file.Next(); event != nullptr; event = file.Next()) {
      if (!first) first.emplace(*event);
      last.emplace(*event);
    }
    if (previous_last && first) gaps.push_back({std::move(*previous_last), std::move(*first)});
    if (last) previous_last = std::move(last);
  }
  if (gaps.empty()) return;
  // One pass over the mirror, keeping the events near the current gap (within kWindowUs
  // of its two ends: the loggers stamp one datagram at slightly different times).
  constexpr int64_t kWindowUs = 1000000;
  // The mirror's parts one after the other: a respawned mirror's part starts after the last.
  std::vector<std::unique_ptr<File>> mirror_files;
  for (const std::string& file : mirror) mirror_files.push_back(std::make_unique<File>(file));
  size_t current = 0;
  const auto next_mirror_event = [&]() -> const lcm::LogEvent* {
    for (; current < mirror_files.size(); ++current) {
      if (const lcm::LogEvent* event = mirror_files[current]->Next()) return event;
    }
    return nullptr;
  };
  std::deque<OwnedEvent> window;
  size_t g = 0;
  const auto resolve = [&] {
    const Gap& gap = gaps[g];
    // The mirror's copy of the gap's last event before (the one closest in time), and of
    // its first event after it.
    std::optional<size_t> start, end;
    for (size_t i = 0; i < window.size(); ++i) {
      if (SameEvent(window[i].event, gap.last.event) &&
          (!start || std::llabs(window[i].event.timestamp - gap.last.event.timestamp) <
                         std::llabs(window[*start].event.timestamp - gap.last.event.timestamp))) {
        start = i;
      }
    }
    for (size_t i = start ? *start + 1 : 0; i < window.size() && !end; ++i) {
      if (SameEvent(window[i].event, gap.first.event)) end = i;
    }
    // The two loggers stamp one datagram microseconds to milliseconds apart: the filled
    // events keep the mirror's order and are stamped inside the gap, so that the merge by
    // receive time puts them between the two parts, never among their events.
    int64_t stamp = gap.last.event.timestamp;
    for (size_t i = start ? *start + 1 : 0; i < (end ? *end : window.size()); ++i) {
      const int64_t t = window[i].event.timestamp;
      // An unmatched end is bounded by the other logger's receive time.
      if ((!start && t <= gap.last.event.timestamp) || (!end && t >= gap.first.event.timestamp)) continue;
      stamp = std::min(std::max(t, stamp + 1), gap.first.event.timestamp - 1);
      filled_.push_back(window[i]);
      filled_.back().event.timestamp = stamp;
    }
    ++g;
  };
  for (const lcm::LogEvent* event = next_mirror_event(); event != nullptr && g < gaps.size();
       event = next_mirror_event()) {
    while (g < gaps.size() && event->timestamp > gaps[g].first.event.timestamp + kWindowUs) resolve();
    if (g == gaps.size()) break;
    while (!window.empty() && window.front().event.timestamp < gaps[g].last.event.timestamp - kWindowUs) {
      window.pop_front();
    }
    if (event->timestamp >= gaps[g].last.event.timestamp - kWindowUs) window.emplace_back(*event);
  }
  while (g < gaps.size()) resolve();
}

LcmLogReader::LcmLogReader(const std::string& path) : path_(path) {
  files_.push_back(std::make_unique<File>(path));
  const std::filesystem::path main(path);
  if (main.filename() == "log.lcm") {
    // Every log's parts by family ("": the main URL's; otherwise a bus's channel); all but
    // log.lcm itself are read beside it.
    const std::map<std::string, std::vector<std::string>> families = LogFamilies(main.parent_path());
    std::vector<std::string> others;
    for (const auto& [family, parts] : families) {
      for (const std::string& part : parts) {
        if (std::filesystem::path(part).filename() != "log.lcm") others.push_back(part);
      }
    }
    std::sort(others.begin(), others.end());
    for (const std::string& other : others) files_.push_back(std::make_unique<File>(other));
    // The mirror loggers (log.mirror): mirror/log.lcm of the main URL, mirror/log.<CHANNEL>.lcm
    // of a bus. A log's gaps are filled from its own mirror only; a log without one (the
    // camera frames') is left as it is.
    const std::map<std::string, std::vector<std::string>> mirrors = LogFamilies(main.parent_path() / "mirror");
    for (const auto& [family, parts] : families) {
      const auto mirror = mirrors.find(family);
      if (parts.size() >= 2 && mirror != mirrors.end()) FillGapsFromMirror(parts, mirror->second);
    }
    std::stable_sort(filled_.begin(), filled_.end(),
                     [](const OwnedEvent& a, const OwnedEvent& b) { return a.event.timestamp < b.event.timestamp; });
  }
  heads_.assign(files_.size(), nullptr);
  for (size_t i = 0; i < files_.size(); ++i) heads_[i] = files_[i]->Next();
}

LcmLogReader::~LcmLogReader() = default;

const lcm::LogEvent* LcmLogReader::Next() {
  // The event returned last is still the head of its file: move that file on now.
  // The mirror's gap events are one more source, after the files (index files_.size()).
  const int filled_source = static_cast<int>(files_.size());
  if (returned_ == filled_source) {
    ++filled_next_;
  } else if (returned_ >= 0) {
    heads_[returned_] = files_[returned_]->Next();
  }
  returned_ = -1;
  const lcm::LogEvent* best = nullptr;
  for (size_t i = 0; i < heads_.size(); ++i) {
    if (heads_[i] != nullptr && (best == nullptr || heads_[i]->timestamp < best->timestamp)) {
      returned_ = static_cast<int>(i);
      best = heads_[i];
    }
  }
  if (filled_next_ < filled_.size() && (best == nullptr || filled_[filled_next_].event.timestamp < best->timestamp)) {
    returned_ = filled_source;
    best = &filled_[filled_next_].event;
  }
  return best;
}

const LcmLogReader::Summary& LcmLogReader::summary() const {
  if (files_.size() == 1 && filled_.empty()) return files_.front()->summary();
  summary_ = Summary{};
  summary_.filled_from_mirror = static_cast<int64_t>(filled_.size());
  summary_.events = summary_.filled_from_mirror;
  for (const OwnedEvent& event : filled_) ++summary_.events_per_channel[event.event.channel];
  for (const auto& file : files_) {
    const Summary& s = file->summary();
    summary_.events += s.events;
    summary_.file_bytes += s.file_bytes;
    summary_.bytes_read += s.bytes_read;
    summary_.complete = summary_.complete && s.complete;
    summary_.skipped_bytes += s.skipped_bytes;
    summary_.resyncs += s.resyncs;
    if (summary_.first_skip_offset < 0) summary_.first_skip_offset = s.first_skip_offset;
    for (const auto& [channel, n] : s.events_per_channel) summary_.events_per_channel[channel] += n;
  }
  return summary_;
}

std::vector<std::string> LcmLogReader::files() const {
  std::vector<std::string> paths;
  for (const auto& file : files_) paths.push_back(file->path());
  return paths;
}

}  // namespace ems::logger
