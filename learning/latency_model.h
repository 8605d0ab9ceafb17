#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ems::learning {

// A policy slot's modelled inference latency (an experiment's `slow_policy.latency` /
// `fast_policy.latency`), so that a rig whose models answer in 2 ms can be run as if
// they were the systems it stands in for (PI0 at ~100 ms per chunk, BC-ViLT at ~10 ms).
struct LatencyConfig {
  std::string kind = "none";         // none | fixed | normal | lognormal | trace
  double mean_ms = 0.0;              // fixed: the latency; normal/lognormal: the mean of the latency
  double std_ms = 0.0;               // normal/lognormal: its standard deviation
  double min_ms = 0.0;               // every draw is at least this
  std::string file;                  // trace: measured latencies in ms, one per line ('#' comments)
  std::string order = "sequential";  // trace: sequential (in file order, wrapping) | random
  uint64_t seed = 0;                 // with (episode, decision) fixes every draw

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("kind", &kind);
    archive->Visit("mean_ms", &mean_ms);
    archive->Visit("std_ms", &std_ms);
    archive->Visit("min_ms", &min_ms);
    archive->Visit("file", &file);
    archive->Visit("order", &order);
    archive->Visit("seed", &seed);
  }
};

// Draws latencies deterministically: the same (seed, episode, decision) always gives
// the same draw (a trace in sequential order counts draws instead). Throws
// std::invalid_argument naming the field for a bad config or an unreadable trace.
class LatencyModel {
 public:
  explicit LatencyModel(LatencyConfig config = {});
  bool enabled() const { return config_.kind != "none"; }
  double SampleMs(int64_t episode_id, int64_t decision_id);
  const LatencyConfig& config() const { return config_; }

 private:
  LatencyConfig config_;
  std::vector<double> trace_ms_;
  size_t next_ = 0;  // sequential trace: the next entry
  double log_mu_ = 0.0, log_sigma_ = 0.0;
};

// The control ticks a modelled inference holds the arm in lockstep: a latency within one
// control period is absorbed by the tick it was asked in (as a synchronous 20 Hz loop
// whose policy answers within the period); a longer one delays the first action to the
// first tick that starts after it is ready: ceil(latency / period). 120 ms at 50 ms -> 3.
int LatencyTicks(double latency_ms, double control_period_ms);

}  // namespace ems::learning
