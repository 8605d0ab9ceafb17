#include "analysis/progress_bar.h"

#include <unistd.h>

#include <algorithm>

namespace ems::analysis {

ProgressBar::ProgressBar(std::string label, std::FILE* stream)
    : label_(std::move(label)), stream_(stream), terminal_(isatty(fileno(stream)) != 0) {}

void ProgressBar::Update(int64_t done_bytes, int64_t total_bytes) {
  done_bytes_ = done_bytes;
  total_bytes_ = total_bytes;
  if (!terminal_ && total_bytes < 20'000'000) return;
  const auto now = std::chrono::steady_clock::now();
  if (drawn_ && !force_ && now - last_draw_ < std::chrono::milliseconds(terminal_ ? 100 : 2000)) return;
  last_draw_ = now;
  drawn_ = true;
  constexpr int kWidth = 30;
  const double fraction = total_bytes > 0 ? std::clamp(static_cast<double>(done_bytes) / total_bytes, 0.0, 1.0) : 1.0;
  const int filled = static_cast<int>(fraction * kWidth);
  std::fprintf(stream_, "%s%s [%s%s] %3d%% %.1f/%.1f MB%s", terminal_ ? "\r" : "", label_.c_str(),
               std::string(filled, '#').c_str(), std::string(kWidth - filled, ' ').c_str(),
               static_cast<int>(fraction * 100), done_bytes / 1e6, total_bytes / 1e6, terminal_ ? "" : "\n");
  std::fflush(stream_);
}

void ProgressBar::Finish() {
  if (!drawn_) return;
  force_ = true;
  Update(done_bytes_, total_bytes_);
  force_ = false;
  if (terminal_) std::fputc('\n', stream_);
  drawn_ = false;
}

}  // namespace ems::analysis
