#include "analysis/success_rate.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace ems::analysis {
namespace {

// Reference values of the Wilson score interval at z = 1.96.
TEST(WilsonInterval, KnownValues) {
  const Interval half = WilsonInterval(5, 10);
  EXPECT_NEAR(half.low, 0.2366, 1e-4);
  EXPECT_NEAR(half.high, 0.7634, 1e-4);
  const Interval none = WilsonInterval(0, 10);
  EXPECT_DOUBLE_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.2775, 1e-4);
  const Interval all = WilsonInterval(50, 50);
  EXPECT_NEAR(all.low, 0.9287, 1e-4);
  EXPECT_DOUBLE_EQ(all.high, 1.0);
}

TEST(WilsonInterval, RejectsImpossibleCounts) {
  EXPECT_THROW(WilsonInterval(3, 2), std::invalid_argument);
  EXPECT_THROW(WilsonInterval(-1, 2), std::invalid_argument);
  const Interval empty = WilsonInterval(0, 0);
  EXPECT_DOUBLE_EQ(empty.low, 0.0);
  EXPECT_DOUBLE_EQ(empty.high, 1.0);
}

}  // namespace
}  // namespace ems::analysis
