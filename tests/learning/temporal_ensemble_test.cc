#include "learning/temporal_ensemble.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace ems::learning {
namespace {

TEST(TemporalEnsemble, AveragesEveryPredictionOfTheTickWithExponentialWeights) {
  TemporalEnsemble ensemble(0.5);
  // 1-D actions, chunks of 3: the prediction made at tick t for tick t + r is 10 t + r.
  auto chunk = [](int t) { return std::vector<float>{10.0f * t, 10.0f * t + 1, 10.0f * t + 2}; };
  EXPECT_FLOAT_EQ(ensemble.Add(0, chunk(0), 1)[0], 0.0f);
  // Tick 1: predictions 1 (from tick 0, the oldest: weight 1) and 10 (weight e^-0.5).
  const double w = std::exp(-0.5);
  EXPECT_FLOAT_EQ(ensemble.Add(1, chunk(1), 1)[0], static_cast<float>((1.0 + 10.0 * w) / (1.0 + w)));
  // Tick 2: 2, 11, 20 with weights 1, e^-0.5, e^-1.
  EXPECT_FLOAT_EQ(ensemble.Add(2, chunk(2), 1)[0],
                  static_cast<float>((2.0 + 11.0 * w + 20.0 * w * w) / (1.0 + w + w * w)));
  // Tick 3: the chunk of tick 0 no longer covers it and is forgotten.
  EXPECT_FLOAT_EQ(ensemble.Add(3, chunk(3), 1)[0],
                  static_cast<float>((12.0 + 21.0 * w + 30.0 * w * w) / (1.0 + w + w * w)));
  EXPECT_EQ(ensemble.stored(), 3u);
}

TEST(TemporalEnsemble, AGapKeepsOnlyWhatStillCoversTheTick) {
  TemporalEnsemble ensemble(0.0);  // plain mean
  ensemble.Add(0, {0.0f, 0.0f, 2.0f, 2.0f, 4.0f, 4.0f}, 2);
  // Tick 2 (tick 1 went to the other system): row 2 of tick 0's chunk and the new row 0.
  const std::vector<float> out = ensemble.Add(2, {6.0f, 8.0f, 0.0f, 0.0f, 0.0f, 0.0f}, 2);
  EXPECT_FLOAT_EQ(out[0], 5.0f);
  EXPECT_FLOAT_EQ(out[1], 6.0f);
  // Long after: only the new prediction.
  EXPECT_FLOAT_EQ(ensemble.Add(10, {1.0f, 1.0f}, 2)[0], 1.0f);
  ensemble.Reset();
  EXPECT_EQ(ensemble.stored(), 0u);
  EXPECT_THROW(ensemble.Add(0, {1.0f, 2.0f, 3.0f}, 2), std::invalid_argument);
  ensemble.Add(5, {1.0f, 1.0f}, 2);
  EXPECT_THROW(ensemble.Add(4, {1.0f, 1.0f}, 2), std::invalid_argument);
}

}  // namespace
}  // namespace ems::learning
