#include "learning/latency_model.h"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "tests/test_temp.h"

namespace ems::learning {
namespace {

TEST(LatencyTicks, HoldsTheArmOnlyPastOneControlPeriod) {
  EXPECT_EQ(LatencyTicks(0.0, 50.0), 0);
  EXPECT_EQ(LatencyTicks(10.0, 50.0), 0);  // System 1 at ~100 Hz: within its tick
  EXPECT_EQ(LatencyTicks(50.0, 50.0), 0);
  EXPECT_EQ(LatencyTicks(50.1, 50.0), 2);
  EXPECT_EQ(LatencyTicks(100.0, 50.0), 2);  // PI0 at 10 Hz
  EXPECT_EQ(LatencyTicks(120.0, 50.0), 3);
  EXPECT_EQ(LatencyTicks(150.0, 50.0), 3);
  EXPECT_THROW(LatencyTicks(10.0, 0.0), std::invalid_argument);
}

TEST(LatencyModel, FixedNormalAndLognormalDrawsAreSeededAndClamped) {
  LatencyConfig fixed;
  fixed.kind = "fixed";
  fixed.mean_ms = 120.0;
  LatencyModel model(fixed);
  EXPECT_DOUBLE_EQ(model.SampleMs(1, 1), 120.0);
  EXPECT_DOUBLE_EQ(model.SampleMs(9, 4), 120.0);
  EXPECT_DOUBLE_EQ(LatencyModel().SampleMs(1, 1), 0.0);
  EXPECT_FALSE(LatencyModel().enabled());

  LatencyConfig normal;
  normal.kind = "normal";
  normal.mean_ms = 100.0;
  normal.std_ms = 20.0;
  normal.min_ms = 40.0;
  normal.seed = 3;
  LatencyModel a(normal), b(normal);
  double sum = 0, sum_sq = 0, low = 1e9;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double x = a.SampleMs(1 + i / 50, 1 + i % 50);
    EXPECT_EQ(x, b.SampleMs(1 + i / 50, 1 + i % 50));  // the same (episode, decision): the same draw
    sum += x;
    sum_sq += x * x;
    low = std::min(low, x);
  }
  const double mean = sum / n, std = std::sqrt(sum_sq / n - mean * mean);
  EXPECT_NEAR(mean, 100.0, 0.6);
  EXPECT_NEAR(std, 20.0, 0.6);
  EXPECT_GE(low, 40.0);
  normal.seed = 4;
  EXPECT_NE(LatencyModel(normal).SampleMs(1, 1), a.SampleMs(1, 1));

  LatencyConfig lognormal = normal;
  lognormal.kind = "lognormal";
  lognormal.min_ms = 0.0;
  LatencyModel c(lognormal);
  sum = sum_sq = 0;
  for (int i = 0; i < n; ++i) {
    const double x = c.SampleMs(1 + i / 50, 1 + i % 50);
    EXPECT_GT(x, 0.0);
    sum += x;
    sum_sq += x * x;
  }
  EXPECT_NEAR(sum / n, 100.0, 0.6);
  EXPECT_NEAR(std::sqrt(sum_sq / n - (sum / n) * (sum / n)), 20.0, 0.8);
}

TEST(LatencyModel, TracesReplayMeasuredLatencies) {
  const std::string path = ems::testing::TempPath("trace.txt");
  std::ofstream(path) << "# measured on a GPU server, ms\n95.5\n\n101.25  # warm\n130\n";
  LatencyConfig trace;
  trace.kind = "trace";
  trace.file = path;
  LatencyModel sequential(trace);
  const double expected[] = {95.5, 101.25, 130.0, 95.5, 101.25};
  for (double value : expected) EXPECT_DOUBLE_EQ(sequential.SampleMs(1, 1), value);
  trace.order = "random";
  LatencyModel random(trace), again(trace);
  for (int d = 1; d < 30; ++d) {
    const double x = random.SampleMs(2, d);
    EXPECT_TRUE(x == 95.5 || x == 101.25 || x == 130.0) << x;
    EXPECT_EQ(x, again.SampleMs(2, d));
  }
}

TEST(LatencyModel, BadConfigsNameTheField) {
  auto message = [](LatencyConfig config) {
    try {
      LatencyModel model(config);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  LatencyConfig c;
  c.kind = "gamma";
  EXPECT_EQ(message(c), "latency.kind: expected none, fixed, normal, lognormal or trace, got 'gamma'");
  c.kind = "fixed";
  EXPECT_EQ(message(c), "latency.mean_ms: must be > 0 for kind fixed");
  c.mean_ms = -1;
  EXPECT_EQ(message(c), "latency.mean_ms: must be finite and >= 0, got -1.000000");
  c.kind = "trace";
  c.mean_ms = 0;
  c.file = ems::testing::TempPath("missing.txt");
  EXPECT_EQ(message(c), "latency.file: cannot read '" + c.file + "'");
  std::ofstream(c.file) << "12\nfast\n";
  EXPECT_EQ(message(c), "latency.file: " + c.file + " line 2: 'fast' is not a number of ms");
}

}  // namespace
}  // namespace ems::learning
