// Known answers for IQL on two discrete actions: the tau-expectile of a 0/1 coin is
// tau, V learns it, and the AWR policy matches the closed form
// pi(a) ~ mu(a) min(exp(beta A(a)), clip).
#include <cmath>

#include <gtest/gtest.h>

#include "learning/rl/iql.h"
#include "tests/test_temp.h"

namespace ems::learning::rl {
namespace {

TEST(Expectile, OfAFairCoinIsTau) {
  std::vector<double> coin;
  for (int i = 0; i < 500; ++i) coin.push_back(i % 2);
  for (double tau : {0.1, 0.5, 0.7, 0.9}) {
    const double m = SampleExpectile(coin, tau);
    EXPECT_NEAR(m, tau, 1e-12) << "tau " << tau;
    auto mean_loss = [&](double x) {
      double loss = 0;
      for (double c : coin) loss += ExpectileLoss(c - x, tau) / coin.size();
      return loss;
    };
    EXPECT_LT(mean_loss(m), mean_loss(m + 0.01));
    EXPECT_LT(mean_loss(m), mean_loss(m - 0.01));
  }
}

TEST(Awr, ClosedFormPolicyWithClipping) {
  const Vector behaviour = Vector::Constant(2, 0.5);
  Vector advantages(2);
  advantages << -0.3, 0.7;
  const Vector pi = AwrPolicy(behaviour, advantages, 3.0, 100.0);
  EXPECT_NEAR(pi[1], 1.0 / (1.0 + std::exp(-3.0)), 1e-12);  // exp(beta (A1 - A0)) = e^3
  advantages << -0.5, 0.5;
  const Vector clipped = AwrPolicy(behaviour, advantages, 10.0, 100.0);  // e^5 = 148 -> 100
  EXPECT_NEAR(clipped[1], 100.0 / (100.0 + std::exp(-5.0)), 1e-12);
}

IqlConfig TestConfig(double tau, double beta) {
  IqlConfig c;
  c.hidden = {32, 32};
  c.expectile = tau;
  c.beta = beta;
  c.learning_rate = 1e-3;
  c.polyak = 0.05;
  c.batch_size = 64;
  c.seed = 5;
  return c;
}

Transition OneStep(int action, double reward) {
  Transition t;
  t.state = Vector::Zero(1);
  t.next_state = Vector::Zero(1);
  t.action = action;
  t.reward = reward;
  t.done = true;
  return t;
}

TEST(IqlLearner, LearnsQExpectileValueAndTheAwrPolicy) {
  // Both actions logged equally often; fast gives 0, slow gives 1: Q = [0, 1], the
  // V expectile of the coin {0, 1} is tau, and A = [-tau, 1 - tau].
  const double tau = 0.7, beta = 3.0;
  std::vector<Transition> data;
  for (int i = 0; i < 100; ++i) data.push_back(OneStep(i % 2, i % 2));
  IqlLearner learner(1, TestConfig(tau, beta));
  for (int i = 0; i < 4000; ++i) learner.Update(data);
  const Vector s = Vector::Zero(1);
  const Vector q = learner.QValues(s);
  EXPECT_NEAR(q[0], 0.0, 0.05);
  EXPECT_NEAR(q[1], 1.0, 0.05);
  EXPECT_NEAR(learner.Value(s), tau, 0.05);
  Vector advantages(2);
  advantages << -tau, 1 - tau;
  const Vector expected = AwrPolicy(Vector::Constant(2, 0.5), advantages, beta, 100.0);
  EXPECT_NEAR(learner.Policy(s)[1], expected[1], 0.03);
  EXPECT_EQ(learner.Act(s), 1);
}

TEST(IqlLearner, NormalisedAdvantagesLiftATinyAdvantageThatPlainAwrIgnores) {
  // Behaviour 80 % fast (reward 0), 20 % slow (reward 0.01), as spread rewards are:
  // Q = [0, 0.01], V = the 0.7-expectile = 0.0037, A = [-0.0037, 0.0063]. Plain AWR
  // weights are exp(3 A) ~ 1, so pi copies the behaviour (pi(slow) ~ 0.2); normalised
  // over the batch, A becomes about [-0.5, 2] and pi(slow) ~ 0.99.
  std::vector<Transition> data;
  for (int i = 0; i < 100; ++i) data.push_back(i % 5 == 0 ? OneStep(1, 0.01) : OneStep(0, 0.0));
  const Vector s = Vector::Zero(1);
  IqlConfig plain_config = TestConfig(0.7, 3.0);
  IqlLearner plain(1, plain_config);
  IqlConfig normalised_config = plain_config;
  normalised_config.normalise_advantages = true;
  IqlLearner normalised(1, normalised_config);
  IqlConfig greedy_config = plain_config;
  greedy_config.extraction = "greedy-q";
  IqlLearner greedy(1, greedy_config);
  for (int i = 0; i < 4000; ++i) {
    plain.Update(data);
    normalised.Update(data);
    greedy.Update(data);
  }
  EXPECT_NEAR(plain.QValues(s)[1] - plain.QValues(s)[0], 0.01, 0.004);
  EXPECT_NEAR(plain.Policy(s)[1], 0.2, 0.05);
  EXPECT_EQ(plain.Act(s), 0);
  EXPECT_GT(normalised.Policy(s)[1], 0.9);
  EXPECT_EQ(normalised.Act(s), 1);
  // Greedy-Q extraction acts on the critics: slow, although its policy copies the data.
  EXPECT_NEAR(greedy.Policy(s)[1], 0.2, 0.05);
  EXPECT_EQ(greedy.Act(s), 1);
  EXPECT_THROW(IqlConfigFromJson({{"extraction", "argmax"}}), std::invalid_argument);
}

TEST(IqlLearner, CheckpointResumesBitIdentically) {
  std::vector<Transition> data;
  for (int i = 0; i < 20; ++i) data.push_back(OneStep(i % 2, i % 3));
  IqlLearner a(1, TestConfig(0.7, 3.0));
  for (int i = 0; i < 50; ++i) a.Update(data);
  const std::string path = ems::testing::TempPath("iql_checkpoint.json");
  a.SaveCheckpoint(path);
  IqlLearner b(1, TestConfig(0.7, 3.0));
  b.LoadCheckpoint(path);
  for (int i = 0; i < 20; ++i) {
    a.Update(data);
    b.Update(data);
  }
  EXPECT_EQ(a.QValues(Vector::Zero(1)), b.QValues(Vector::Zero(1)));
  EXPECT_EQ(a.Policy(Vector::Zero(1)), b.Policy(Vector::Zero(1)));
  IqlLearner other(1, TestConfig(0.9, 3.0));
  EXPECT_THROW(other.LoadCheckpoint(path), std::runtime_error);
}

}  // namespace
}  // namespace ems::learning::rl
