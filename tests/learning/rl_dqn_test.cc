// Known answers for the enhanced DQN: double-Q targets, and probe MDPs whose Q-values
// are known (as in the usual DQN debugging probes), learned with every part on and
// with every part off.
#include <cmath>

#include <gtest/gtest.h>

#include "learning/rl/dqn.h"
#include "learning/rl/reward.h"

namespace ems::learning::rl {
namespace {

TEST(DoubleQ, PicksTheOnlineArgmaxWhichDiffersFromThePlainMax) {
  // Sample 0: online prefers action 0, target prefers action 1.
  Matrix online(2, 2), target(2, 2);
  online << 5.0, 0.0,
            1.0, 2.0;
  target << 1.0, 4.0,
            3.0, 6.0;
  const Vector rewards = Vector::Constant(2, 0.5), discounts = Vector::Constant(2, 0.9);
  const DoubleQTargets dbl = ComputeTargets(online, target, rewards, discounts, true);
  const DoubleQTargets plain = ComputeTargets(online, target, rewards, discounts, false);
  EXPECT_EQ(dbl.next_actions[0], 0);
  EXPECT_EQ(plain.next_actions[0], 1);
  EXPECT_DOUBLE_EQ(dbl.targets[0], 0.5 + 0.9 * 1.0);    // target's Q of the online argmax
  EXPECT_DOUBLE_EQ(plain.targets[0], 0.5 + 0.9 * 3.0);  // max of the target's Q
  EXPECT_EQ(dbl.next_actions[1], 1);  // sample 1: both agree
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
    EXPECT_EQ(std::string(error.what()), "replay config: unknown key 'alpah'");
  }
  EXPECT_THROW(RewardConfigFromJson({{"slow_cost", 0.1}}), std::invalid_argument);
  EXPECT_EQ(RewardConfigFromJson({{"slow_call_cost", 0.1}}).slow_call_cost, 0.1);
}

}  // namespace
}  // namespace ems::learning::rl
