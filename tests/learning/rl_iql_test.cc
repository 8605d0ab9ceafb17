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
