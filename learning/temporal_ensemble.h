#pragma once

#include <cstddef>
#include <deque>
#include <vector>

namespace ems::learning {

// Temporal ensembling of overlapping chunk predictions (as ACT executes its chunks): a
// policy that predicts k actions every tick but executes one averages, for the current
// tick, every stored prediction that covers it, with weights exp(-decay * i), i = 0 the
// oldest prediction. Predictions from before a gap in the ticks still count for the
// ticks they cover; Reset() at every episode start.
class TemporalEnsemble {
 public:
  explicit TemporalEnsemble(double decay = 0.01) : decay_(decay) {}

  void Reset() { predictions_.clear(); }
  // Adds `rows` (num_rows x dim, row r for tick + r) predicted at `tick`, and returns the
  // ensembled dim-vector for `tick`. Ticks must not decrease within an episode.
  std::vector<float> Add(int tick, const std::vector<float>& rows, int dim);
  size_t stored() const { return predictions_.size(); }

 private:
  struct Prediction {
    int tick = 0;
    std::vector<float> rows;
  };
  double decay_;
  std::deque<Prediction> predictions_;  // oldest first
};

}  // namespace ems::learning
