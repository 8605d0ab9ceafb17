#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace ems::analysis {

// A one-line progress bar on a terminal stream ("label [#####     ] 52% 13.1/25.2 MB").
// Redraws at most every 100 ms; prints nothing when the stream is not a terminal and the
// work is small (< 20 MB), so scripts and tests stay quiet. Finish() ends the line.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label, std::FILE* stream = stderr);
  void Update(int64_t done_bytes, int64_t total_bytes);
  // Draws the final state (if anything was drawn) and ends the line.
  void Finish();

 private:
  std::string label_;
  std::FILE* stream_;
  bool terminal_;
  bool drawn_ = false;
  bool force_ = false;
  int64_t done_bytes_ = 0, total_bytes_ = 0;
  std::chrono::steady_clock::time_point last_draw_;
};

}  // namespace ems::analysis
