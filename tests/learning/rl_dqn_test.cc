// Known answers for the enhanced DQN: double-Q targets, and probe MDPs whose Q-values
// are known (as in the usual DQN debugging probes), learned with every part on and
// with every part off.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "learning/rl/dqn.h"
#include "learning/rl/reward.h"

namespace ems::learning::rl {
namespace {

TEST(DoubleQ, PicksTheOnlineArgmaxWhichDiffersFromThePlainMax) {
  // Sample 0: online prefers action 0, target prefers action 1.
  Matrix online(2, 2), target(2, 2);
  online << 5.0, 0.0, 1.0, 2.0;
  target << 1.0, 4.0, 3.0, 6.0;
  const Vector rewards = Vector::Constant(2, 0.5), discounts = Vector::Constant(2, 0.9);
  const DoubleQTargets dbl = ComputeTargets(online, target, rewards, discounts, true);
  const DoubleQTargets plain = ComputeTargets(online, target, rewards, discounts, false);
  EXPECT_EQ(dbl.next_actions[0], 0);
  EXPECT_EQ(plain.next_actions[0], 1);
  EXPECT_DOUBLE_EQ(dbl.targets[0], 0.5 + 0.9 * 1.0);    // target's Q of the online argmax
  EXPECT_DOUBLE_EQ(plain.targets[0], 0.5 + 0.9 * 3.0);  // max of the target's Q
  EXPECT_EQ(dbl.next_actions[1], 1);                    // sample 1: both agree
  EXPECT_DOUBLE_EQ(dbl.targets[1], plain.targets[1]);
}

Transition Step(double s, int a, double r, double s_next, bool done) {
  Transition t;
  t.state = Vector::Constant(1, s);
  t.action = a;
  t.reward = r;
  t.next_state = Vector::Constant(1, s_next);
  t.done = done;
  return t;
}

DqnConfig ProbeConfig(bool enhanced) {
  DqnConfig c;
  c.hidden = {32, 32};
  c.dueling = c.noisy = c.double_q = enhanced;
  c.replay.prioritized = enhanced;
  c.replay.capacity = 1000;
  c.replay.beta_anneal_updates = 1500;
  c.learning_rate = 3e-3;
  c.batch_size = 32;
  c.target_sync_every = 100;
  c.learning_starts = 1;
  c.noisy_sigma0 = 0.1;
  c.seed = 17;
  return c;
}

// Trains on a fixed set of transitions (every action logged), then checks Q(s, a).
void ExpectLearnedQ(const std::vector<Transition>& data, const std::vector<std::pair<double, Vector>>& expected,
                    bool enhanced) {
  DqnLearner learner(1, ProbeConfig(enhanced));
  for (int copy = 0; copy < 20; ++copy) {
    for (const Transition& t : data) learner.AddTransition(t);
  }
  for (int i = 0; i < 2000; ++i) learner.Update();
  for (const auto& [s, q] : expected) {
    const Vector learned = learner.QValues(Vector::Constant(1, s));
    for (int a = 0; a < 2; ++a) {
      EXPECT_NEAR(learned[a], q[a], 0.1) << "state " << s << " action " << a << (enhanced ? " (enhanced)" : " (plain)");
    }
  }
}

class DqnProbe : public ::testing::TestWithParam<bool> {};

TEST_P(DqnProbe, ConstantRewardGivesQOne) {
  ExpectLearnedQ({Step(0, 0, 1, 0, true), Step(0, 1, 1, 0, true)}, {{0.0, Vector::Constant(2, 1.0)}}, GetParam());
}

TEST_P(DqnProbe, ObservationDependentRewardGivesPlusMinusOne) {
  ExpectLearnedQ({Step(-1, 0, -1, 0, true), Step(-1, 1, -1, 0, true), Step(1, 0, 1, 0, true), Step(1, 1, 1, 0, true)},
                 {{-1.0, Vector::Constant(2, -1.0)}, {1.0, Vector::Constant(2, 1.0)}}, GetParam());
}

TEST_P(DqnProbe, OneStepDiscountGivesGamma) {
  // s = -1 -> s = 1 with reward 0, then reward 1 and the end: Q(-1) = gamma = 0.99.
  ExpectLearnedQ({Step(-1, 0, 0, 1, false), Step(-1, 1, 0, 1, false), Step(1, 0, 1, 0, true), Step(1, 1, 1, 0, true)},
                 {{-1.0, Vector::Constant(2, 0.99)}, {1.0, Vector::Constant(2, 1.0)}}, GetParam());
}

TEST_P(DqnProbe, ActionDependentRewardGivesMinusOneAndOne) {
  Vector q(2);
  q << -1.0, 1.0;
  ExpectLearnedQ({Step(0, 0, -1, 0, true), Step(0, 1, 1, 0, true)}, {{0.0, q}}, GetParam());
}

INSTANTIATE_TEST_SUITE_P(EnhancedAndPlain, DqnProbe, ::testing::Values(true, false));

TEST(DqnLearner, EvaluationIsDeterministicAndExplorationVaries) {
  DqnLearner learner(3, ProbeConfig(true));
  const Vector s = Vector::Constant(3, 0.3);
  Vector a, b;
  learner.Act(s, false, &a);
  learner.Act(s, false, &b);
  EXPECT_EQ(a, b);
  Vector c, d;
  learner.Act(s, true, &c);
  learner.Act(s, true, &d);
  EXPECT_NE(c, d);  // NoisyNet resamples per exploring decision
}

TEST(DqnLearner, PricesSlowTransitionsWhenItSamplesThem) {
  // Both actions earn 1 in the replay; at a price of 0.4 the slow one is worth 0.6.
  DqnLearner learner(1, ProbeConfig(false));
  for (int copy = 0; copy < 20; ++copy) {
    learner.AddTransition(Step(0, 0, 1, 0, true));
    learner.AddTransition(Step(0, 1, 1, 0, true));
  }
  learner.SetSlowCallCost(0.4);
  for (int i = 0; i < 2000; ++i) learner.Update();
  const Vector q = learner.QValues(Vector::Constant(1, 0.0));
  EXPECT_NEAR(q[0], 1.0, 0.1);
  EXPECT_NEAR(q[1], 0.6, 0.1);
}

TEST(SlowCallPrice, FollowsTheRunningShareByDualAscent) {
  RewardConfig reward;
  reward.target_slow_share = 0.25;
  reward.cost_step = 0.5;
  reward.share_smoothing = 0.5;
  reward.slow_call_cost = 0.1;
  SlowCallPrice price(reward);
  EXPECT_TRUE(price.active());
  EXPECT_DOUBLE_EQ(price.cost(), 0.1);
  price.Observe(0.75);  // the first episode sets the share: 0.1 + 0.5 (0.75 - 0.25)
  EXPECT_DOUBLE_EQ(price.share(), 0.75);
  EXPECT_DOUBLE_EQ(price.cost(), 0.35);
  price.Observe(0.05);  // running share 0.4; the price follows the episode: 0.35 + 0.5 (0.05 - 0.25)
  EXPECT_DOUBLE_EQ(price.share(), 0.4);
  EXPECT_DOUBLE_EQ(price.cost(), 0.25);
  for (int i = 0; i < 20; ++i) price.Observe(0.0);  // never below zero
  EXPECT_DOUBLE_EQ(price.cost(), 0.0);
  RewardConfig fixed;
  fixed.slow_call_cost = 0.2;
  SlowCallPrice constant(fixed);
  constant.Observe(1.0);
  EXPECT_FALSE(constant.active());
  EXPECT_DOUBLE_EQ(constant.cost(), 0.2);
  EXPECT_THROW(RewardConfigFromJson({{"target_slow_share", 1.5}}), std::invalid_argument);
  EXPECT_THROW(RewardConfigFromJson({{"target_slow_share", 0.2}, {"cost_step", 0}}), std::invalid_argument);
  EXPECT_THROW(RewardConfigFromJson({{"target_slow_share", 0.2}, {"share_smoothing", 0}}), std::invalid_argument);
}

TEST(SlowCallPrice, DqnWithDualAscentReachesTheTargetShareAndItsKnownPrice) {
  // A bandit probe with a known answer: one decision per episode on a difficulty
  // x ~ U[0, 1] (the state). The slow system always succeeds, the fast one with
  // probability 1 - x; success earns +1, failure -1. So calling slow is worth 2x more
  // than fast, and at price c the best policy calls slow iff x > c / 2: its slow share
  // is 1 - c / 2. A target share of 0.25 has the price 1.5.
  RewardConfig reward;
  reward.target_slow_share = 0.25;
  reward.cost_step = 0.02;
  reward.share_smoothing = 0.01;
  SlowCallPrice price(reward);
  DqnConfig config = ProbeConfig(true);
  config.replay.capacity = 500;
  // Greedy acting (no NoisyNet, no epsilon): exploration would add slow calls at low x,
  // and the price that holds the exploring share at the target would be higher. The
  // moving threshold itself tries both systems across the difficulties.
  config.noisy = false;
  config.epsilon_start = config.epsilon_end = 0;
  // Squared error: with +-1 outcomes a Huber loss estimates something between the mean
  // and the median of the fast system's return, and the known price would move.
  config.huber_delta = 0;
  DqnLearner learner(1, config);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double price_sum = 0;
  int priced = 0;
  const int episodes = 6000;
  for (int episode = 0; episode < episodes; ++episode) {
    const double x = unit(rng);
    const int action = learner.Act(Vector::Constant(1, x), true);
    const bool success = action == 1 || unit(rng) < 1 - x;
    learner.AddTransition(Step(x, action, success ? 1 : -1, x, true));
    price.Observe(action);
    learner.SetSlowCallCost(price.cost());
    if (learner.ReadyToUpdate()) learner.Update();
    if (episode >= episodes - 1000) price_sum += price.cost(), ++priced;
  }
  EXPECT_NEAR(price_sum / priced, 1.5, 0.25);
  EXPECT_NEAR(price.share(), 0.25, 0.06);
  int slow = 0;  // the greedy policy on a grid of difficulties
  for (int i = 0; i < 100; ++i) slow += learner.Act(Vector::Constant(1, (i + 0.5) / 100), false);
  EXPECT_NEAR(slow / 100.0, 0.25, 0.1);
}

TEST(DqnConfig, UnknownKeyIsAnErrorNamingIt) {
  try {
    DqnConfigFromJson({{"gama", 0.9}});
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("'gama'"), std::string::npos);
  }
}

TEST(DqnConfig, NestedSectionsMergeOverTheirDefaultsAndRejectTypos) {
  const DqnConfig c = DqnConfigFromJson({{"replay", {{"alpha", 0.7}}}});
  EXPECT_EQ(c.replay.alpha, 0.7);
  EXPECT_EQ(c.replay.capacity, ReplayConfig().capacity);
  EXPECT_EQ(c.gamma, DqnConfig().gamma);
  try {
    DqnConfigFromJson({{"replay", {{"alpah", 0.7}}}});
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_EQ(std::string(error.what()), "dqn config: unknown key 'replay.alpah'");
  }
  EXPECT_THROW(RewardConfigFromJson({{"slow_cost", 0.1}}), std::invalid_argument);
  EXPECT_EQ(RewardConfigFromJson({{"slow_call_cost", 0.1}}).slow_call_cost, 0.1);
}

}  // namespace
}  // namespace ems::learning::rl
