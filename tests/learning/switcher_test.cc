// The fixed-schedule switcher kinds of the registry: every-k's known cycle, and the
// seeded random behaviour switcher's frequency, repeatability and bounds.
#include <algorithm>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "learning/switcher.h"

namespace ems::learning {
namespace {

std::vector<int8_t> Decisions(Switcher& switcher, int count, int64_t episode_seed = 0) {
  std::vector<int8_t> systems;
  switcher.StartEpisode();
  for (int i = 0; i < count; ++i) {
    SwitchInput input;
    input.decision_id = i + 1;
    input.episode_seed = episode_seed;
    systems.push_back(switcher.Decide(input).system);
  }
  return systems;
}

SwitcherConfig RandomConfig(double slow_probability, uint64_t seed) {
  SwitcherConfig config;
  config.kind = "random";
  config.slow_probability = slow_probability;
  config.seed = seed;
  return config;
}

// Decisions at the boundaries an episode would reach: a slow chunk covers 5 ticks, a
// fast one `fast_chunk`.
std::vector<std::pair<int, int8_t>> Schedule(Switcher& switcher, int ticks, int fast_chunk) {
  std::vector<std::pair<int, int8_t>> decisions;
  switcher.StartEpisode();
  for (int tick = 0; tick < ticks;) {
    SwitchInput input;
    input.decision_id = static_cast<int64_t>(decisions.size()) + 1;
    input.tick = tick;
    const int8_t system = switcher.Decide(input).system;
    decisions.push_back({tick, system});
    tick += system == kSystemSlow ? 5 : fast_chunk;
  }
  return decisions;
}

TEST(EveryKSwitcher, OneSlowChunkThenThreeChunkSlotsOfFastSteps) {
  SwitcherConfig config;
  config.kind = "every-k";
  config.every_k = 4;
  config.slow_chunk_length = 5;
  auto switcher = MakeSwitcher(config);
  // One fast action per chunk: slow, 15 fast decisions, slow (the published cycle).
  const auto one = Schedule(*switcher, 45, 1);
  ASSERT_EQ(one.size(), 33u);
  for (int i = 0; i < 33; ++i) EXPECT_EQ(one[i].second, i % 16 == 0 ? kSystemSlow : kSystemFast) << i;
  EXPECT_EQ(one[16].first, 20);
  // Fast chunks of 4: slow at 0, fast at 5, 9, 13, 17, slow again at 21 (the cycle's
  // 20 ticks are over), and the same from a new episode's start.
  const auto four = Schedule(*switcher, 42, 4);
  const std::vector<std::pair<int, int8_t>> expected = {
      {0, kSystemSlow},  {5, kSystemFast},  {9, kSystemFast},  {13, kSystemFast}, {17, kSystemFast},
      {21, kSystemSlow}, {26, kSystemFast}, {30, kSystemFast}, {34, kSystemFast}, {38, kSystemFast}};
  EXPECT_EQ(four, expected);
  EXPECT_EQ(switcher->algorithm(), "every-4");
}

TEST(RandomSwitcher, SlowAtTheConfiguredRateRepeatablyPerSeed) {
  SwitcherConfig config = RandomConfig(0.2, 7);
  auto a = MakeSwitcher(config);
  auto b = MakeSwitcher(config);
  const std::vector<int8_t> first = Decisions(*a, 20000);
  EXPECT_EQ(first, Decisions(*b, 20000));  // same seed and ids: the same decisions
  int slow = 0;
  for (int8_t s : first) slow += s == kSystemSlow;
  EXPECT_NEAR(slow / 20000.0, 0.2, 0.01);     // binomial sd 0.0028
  EXPECT_NE(first, Decisions(*a, 20000, 1));  // another episode: other decisions
  config.seed = 8;
  EXPECT_NE(first, Decisions(*MakeSwitcher(config), 20000));
  EXPECT_EQ(a->algorithm(), "random-0.20");
}

TEST(RandomSwitcher, ProbabilityZeroAndOneAreConstantAndOutsideIsAnError) {
  SwitcherConfig config = RandomConfig(0, 0);
  for (int8_t s : Decisions(*MakeSwitcher(config), 1000)) EXPECT_EQ(s, kSystemFast);
  config.slow_probability = 1;
  for (int8_t s : Decisions(*MakeSwitcher(config), 1000)) EXPECT_EQ(s, kSystemSlow);
  config.slow_probability = 1.5;
  EXPECT_THROW(MakeSwitcher(config), std::invalid_argument);
}

TEST(RandomSwitcher, AMixtureGivesEachEpisodeOneOfItsChances) {
  SwitcherConfig config = RandomConfig(0.2, 3);
  config.slow_probabilities = {0.0, 1.0};
  auto switcher = MakeSwitcher(config);
  EXPECT_EQ(switcher->algorithm(), "random-0.00/1.00");
  int slow_episodes = 0;
  for (int episode = 0; episode < 400; ++episode) {
    const std::vector<int8_t> systems = Decisions(*switcher, 30, episode);
    const int slow = static_cast<int>(std::count(systems.begin(), systems.end(), kSystemSlow));
    EXPECT_TRUE(slow == 0 || slow == 30) << "episode " << episode << ": " << slow << " slow of 30";
    slow_episodes += slow == 30;
  }
  EXPECT_NEAR(slow_episodes / 400.0, 0.5, 0.08);  // binomial sd 0.025
  config.slow_probabilities = {0.1, -0.5};
  EXPECT_THROW(MakeSwitcher(config), std::invalid_argument);
}

}  // namespace
}  // namespace ems::learning
