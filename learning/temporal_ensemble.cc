#include "learning/temporal_ensemble.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ems::learning {

std::vector<float> TemporalEnsemble::Add(int tick, const std::vector<float>& rows, int dim) {
  if (dim < 1 || rows.empty() || rows.size() % static_cast<size_t>(dim) != 0) {
    throw std::invalid_argument("TemporalEnsemble: " + std::to_string(rows.size()) +
                                " values is not a whole number of " + std::to_string(dim) + "-D actions");
  }
  if (!predictions_.empty() && tick < predictions_.back().tick) {
    throw std::invalid_argument("TemporalEnsemble: tick " + std::to_string(tick) + " after tick " +
                                std::to_string(predictions_.back().tick));
  }
  predictions_.push_back({tick, rows});
  // Forget what no longer covers this tick (nor any later one).
  while (!predictions_.empty()) {
    const Prediction& oldest = predictions_.front();
    const int covered = static_cast<int>(oldest.rows.size()) / dim;
    if (oldest.tick + covered > tick) break;
    predictions_.pop_front();
  }
  std::vector<double> sum(static_cast<size_t>(dim), 0.0);
  double weight_sum = 0.0;
  int i = 0;  // 0 = the oldest prediction that covers this tick
  for (const Prediction& p : predictions_) {
    const int row = tick - p.tick;
    const double w = std::exp(-decay_ * i++);
    for (int k = 0; k < dim; ++k) sum[k] += w * p.rows[static_cast<size_t>(row) * dim + k];
    weight_sum += w;
  }
  std::vector<float> out(static_cast<size_t>(dim));
  for (int k = 0; k < dim; ++k) out[k] = static_cast<float>(sum[k] / weight_sum);
  return out;
}

}  // namespace ems::learning
