// The relay's impairment model: each datagram's fate is a pure function of the seed,
// the link, the channel and its index, with the configured rates.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "lcmtypes/channels.h"
#include "procs/runtime/node/impairment.h"

namespace ems::procs {
namespace {

TEST(Impairment, ACleanLinkDeliversEveryDatagramOnceAtTheDelay) {
  ImpairmentConfig link;
  link.delay_ms = 50;
  for (uint64_t k = 0; k < 100; ++k) {
    const ImpairmentFate fate = FateOf(link, "to_remote", ems::channels::kCameras, k);
    ASSERT_EQ(fate.delays_ms, std::vector<double>{50.0}) << k;
    EXPECT_FALSE(fate.lost);
    EXPECT_FALSE(fate.duplicated);
  }
  link.loss = 1.0;
  EXPECT_TRUE(FateOf(link, "to_remote", ems::channels::kCameras, 7).lost);
  EXPECT_TRUE(FateOf(link, "to_remote", ems::channels::kCameras, 7).delays_ms.empty());
}

TEST(Impairment, RatesHoldOverManyDatagramsAndTheSameSeedGivesTheSameFates) {
  ImpairmentConfig link;
  link.delay_ms = 50;
  link.jitter_ms = 10;
  link.loss = 0.05;
  link.duplicate = 0.02;
  link.reorder = 0.1;
  link.reorder_extra_ms = 30;
  link.seed = 9;
  const int n = 20000;
  int lost = 0, duplicated = 0, reordered = 0, copies = 0;
  double sum = 0, sum_squares = 0;
  for (int k = 0; k < n; ++k) {
    const ImpairmentFate fate = FateOf(link, "from_remote", ems::channels::kActionSlow, k);
    const ImpairmentFate again = FateOf(link, "from_remote", ems::channels::kActionSlow, k);
    ASSERT_EQ(fate.delays_ms, again.delays_ms);
    lost += fate.lost;
    duplicated += fate.duplicated;
    reordered += fate.reordered;
    ASSERT_EQ(fate.delays_ms.size(), fate.lost ? 0u : fate.duplicated ? 2u : 1u);
    for (double d : fate.delays_ms) {
      ASSERT_GE(d, 0.0);
      ++copies;
      sum += d;
      sum_squares += d * d;
    }
  }
  // Binomial bounds at about 4.5 standard deviations.
  EXPECT_NEAR(lost / double(n), 0.05, 0.0075);
  EXPECT_NEAR(duplicated / double(n - lost), 0.02, 0.0048);
  EXPECT_NEAR(reordered / double(copies), 0.1, 0.01);
  // The mean delay: 50 + 10 % of the copies held back 30 ms more; its std from the jitter and the hold.
  const double mean = sum / copies, variance = sum_squares / copies - mean * mean;
  EXPECT_NEAR(mean, 53.0, 0.5);
  EXPECT_NEAR(std::sqrt(variance), std::sqrt(100.0 + 0.09 * 900.0), 0.5);

  // Another seed, link or channel draws other fates.
  int differ_seed = 0, differ_link = 0, differ_channel = 0;
  ImpairmentConfig other = link;
  other.seed = 10;
  for (int k = 0; k < 200; ++k) {
    const auto base = FateOf(link, "from_remote", ems::channels::kActionSlow, k).delays_ms;
    differ_seed += FateOf(other, "from_remote", ems::channels::kActionSlow, k).delays_ms != base;
    differ_link += FateOf(link, "to_remote", ems::channels::kActionSlow, k).delays_ms != base;
    differ_channel += FateOf(link, "from_remote", ems::channels::kActionFast, k).delays_ms != base;
  }
  EXPECT_GT(differ_seed, 190);
  EXPECT_GT(differ_link, 190);
  EXPECT_GT(differ_channel, 190);
}

// Raising the loss rate drops more datagrams but leaves the delays of the ones that
// still arrive as they were: every draw is made whatever the outcome.
TEST(Impairment, TheLossRateDoesNotShiftTheOtherDraws) {
  ImpairmentConfig low, high;
  low.delay_ms = high.delay_ms = 20;
  low.jitter_ms = high.jitter_ms = 5;
  low.loss = 0.01;
  high.loss = 0.2;
  int compared = 0;
  for (int k = 0; k < 1000; ++k) {
    const ImpairmentFate a = FateOf(low, "to_remote", ems::channels::kTask, k),
                         b = FateOf(high, "to_remote", ems::channels::kTask, k);
    if (a.lost) {
      EXPECT_TRUE(b.lost) << k;
    }
    if (b.lost) continue;
    EXPECT_EQ(a.delays_ms, b.delays_ms) << k;
    ++compared;
  }
  EXPECT_GT(compared, 700);
}

TEST(Impairment, OutOfRangeSettingsNameTheField) {
  const auto message = [](ImpairmentConfig link) {
    try {
      ValidateImpairment(link);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  ImpairmentConfig link;
  EXPECT_EQ(message(link), "");
  link.loss = -0.1;
  EXPECT_EQ(message(link).rfind("loss must be in [0, 1]", 0), 0u);
  link = {};
  link.duplicate = 2;
  EXPECT_EQ(message(link).rfind("duplicate must be in [0, 1]", 0), 0u);
  link = {};
  link.jitter_ms = NAN;
  EXPECT_EQ(message(link).rfind("jitter_ms must be >= 0", 0), 0u);
}

}  // namespace
}  // namespace ems::procs
