// Known answers for the sum tree and proportional prioritized replay.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "learning/rl/replay.h"
#include "tests/test_temp.h"

namespace ems::learning::rl {
namespace {

TEST(SumTree, TotalsAndQueriesOfTheReferenceExample) {
  SumTree tree(4);
  const double leaves[] = {0.5, 1.0, 0.5, 0.5};
  for (int i = 0; i < 4; ++i) tree.Set(i, leaves[i]);
  EXPECT_DOUBLE_EQ(tree.Total(), 2.5);
  EXPECT_DOUBLE_EQ(tree.Min(), 0.5);
  EXPECT_EQ(tree.Find(1.5), 2);
  EXPECT_EQ(tree.Find(0.0), 0);
  EXPECT_EQ(tree.Find(0.49), 0);
  EXPECT_EQ(tree.Find(0.5), 1);
  EXPECT_EQ(tree.Find(1.49), 1);
  EXPECT_EQ(tree.Find(2.0), 3);
  EXPECT_EQ(tree.Find(2.4999), 3);
  tree.Set(1, 0.25);  // updates propagate
  EXPECT_DOUBLE_EQ(tree.Total(), 1.75);
  EXPECT_DOUBLE_EQ(tree.Min(), 0.25);
  EXPECT_EQ(tree.Find(0.7), 1);
}

TEST(SumTree, NonPowerOfTwoCapacityNeverReturnsAnEmptyLeaf) {
  SumTree tree(5);
  for (int i = 0; i < 3; ++i) tree.Set(i, 1.0);
  EXPECT_DOUBLE_EQ(tree.Total(), 3.0);
  EXPECT_EQ(tree.Find(2.999999), 2);
  EXPECT_EQ(tree.Find(3.0), 2);  // at the total: the last positive leaf
  EXPECT_EQ(tree.Find(10.0), 2);
}

ReplayBuffer BufferWithPriorities(const std::vector<double>& td, double alpha) {
  ReplayConfig config;
  config.capacity = static_cast<int>(td.size());
  config.alpha = alpha;
  config.epsilon = 0.0;
  ReplayBuffer buffer(config);
  std::vector<int> indices;
  for (size_t i = 0; i < td.size(); ++i) {
    Transition t;
    t.state = Vector::Zero(1);
    t.next_state = Vector::Zero(1);
    buffer.Add(t);
    indices.push_back(static_cast<int>(i));
  }
  buffer.UpdatePriorities(indices, Eigen::Map<const Vector>(td.data(), td.size()));
  return buffer;
}

TEST(PrioritizedReplay, SamplingFrequencyIsProportionalToPriorityPowerAlpha) {
  const std::vector<double> td = {1.0, 2.0, 3.0, 4.0};
  const double alpha = 0.6;
  ReplayBuffer buffer = BufferWithPriorities(td, alpha);
  double norm = 0;
  for (double p : td) norm += std::pow(p, alpha);
  Rng rng(42);
  std::vector<long> counts(4, 0);
  const int batches = 20000, batch = 16;
  for (int b = 0; b < batches; ++b) {
    for (int index : buffer.Sample(batch, 0.4, rng).indices) ++counts[index];
  }
  for (int i = 0; i < 4; ++i) {
    const double expected = std::pow(td[i], alpha) / norm;
    EXPECT_NEAR(buffer.Probability(i), expected, 1e-12);
    EXPECT_NEAR(static_cast<double>(counts[i]) / (batches * batch), expected, 0.003) << "item " << i;
  }
}

TEST(PrioritizedReplay, ImportanceWeightsNormalisedByTheMaxWeight) {
  const std::vector<double> td = {1.0, 2.0, 3.0, 4.0};
  const double alpha = 0.6, beta = 0.5;
  ReplayBuffer buffer = BufferWithPriorities(td, alpha);
  double norm = 0;
  for (double p : td) norm += std::pow(p, alpha);
  const double max_weight = std::pow(4 * std::pow(1.0, alpha) / norm, -beta);  // of the smallest priority
  Rng rng(1);
  const SampledBatch sample = buffer.Sample(64, beta, rng);
  for (size_t k = 0; k < sample.indices.size(); ++k) {
    const int i = sample.indices[k];
    const double expected = std::pow(4 * std::pow(td[i], alpha) / norm, -beta) / max_weight;
    EXPECT_NEAR(sample.weights[k], expected, 1e-12);
    EXPECT_LE(sample.weights[k], 1.0 + 1e-12);
  }
}

TEST(PrioritizedReplay, NewItemsGetTheMaxPriorityAndBetaAnneals) {
  ReplayBuffer buffer = BufferWithPriorities({0.5, 3.0}, 1.0);
  Transition t;
  t.state = t.next_state = Vector::Zero(1);
  ReplayConfig config = buffer.config();
  config.capacity = 3;
  ReplayBuffer grown(config);
  for (int i = 0; i < 2; ++i) grown.Add(t);
  grown.UpdatePriorities({0, 1}, Vector::Constant(2, 3.0));
  grown.Add(t);
  EXPECT_NEAR(grown.Probability(2), 1.0 / 3.0, 1e-12);
  ReplayConfig anneal;
  anneal.beta_start = 0.4;
  anneal.beta_end = 1.0;
  anneal.beta_anneal_updates = 100;
  EXPECT_DOUBLE_EQ(AnnealedBeta(anneal, 0), 0.4);
  EXPECT_DOUBLE_EQ(AnnealedBeta(anneal, 50), 0.7);
  EXPECT_DOUBLE_EQ(AnnealedBeta(anneal, 1000), 1.0);
}

TEST(PrioritizedReplay, UniformModeHasUnitWeights) {
  ReplayConfig config;
  config.prioritized = false;
  config.capacity = 10;
  ReplayBuffer buffer(config);
  Transition t;
  t.state = t.next_state = Vector::Zero(1);
  for (int i = 0; i < 10; ++i) buffer.Add(t);
  Rng rng(3);
  const SampledBatch sample = buffer.Sample(32, 0.4, rng);
  EXPECT_EQ(sample.weights, Vector::Ones(32));
  EXPECT_DOUBLE_EQ(buffer.Probability(4), 0.1);
}

// An episode of three decisions covering 2, 3 and 1 ticks, slow-fast-slow, the last done.
std::vector<Transition> ThreeDecisions() {
  std::vector<Transition> steps(3);
  const double rewards[] = {0.1, 0.2, 0.3};
  const int ticks[] = {2, 3, 1}, actions[] = {1, 0, 1};
  for (int k = 0; k < 3; ++k) {
    steps[k].state = Vector::Constant(1, k);
    steps[k].next_state = Vector::Constant(1, k + 1);
    steps[k].reward = rewards[k];
    steps[k].steps = ticks[k];
    steps[k].action = actions[k];
    steps[k].done = k == 2;
  }
  return steps;
}

TEST(NStepTransitions, TwoStepReturnsDiscountEachRewardByTheTicksBeforeIt) {
  const std::vector<Transition> two = NStepTransitions(ThreeDecisions(), 2, 0.9);
  ASSERT_EQ(two.size(), 3u);
  EXPECT_EQ(two[0].action, 1);
  EXPECT_DOUBLE_EQ(two[0].state[0], 0);
  EXPECT_NEAR(two[0].reward, 0.1 + 0.81 * 0.2, 1e-12);
  EXPECT_NEAR(two[0].slow_calls, 1.0, 1e-12);
  EXPECT_EQ(two[0].steps, 5);
  EXPECT_DOUBLE_EQ(two[0].next_state[0], 2);  // bootstraps from decision 2's state
  EXPECT_FALSE(two[0].done);
  EXPECT_EQ(two[1].action, 0);
  EXPECT_NEAR(two[1].reward, 0.2 + 0.729 * 0.3, 1e-12);
  EXPECT_NEAR(two[1].slow_calls, 0.729, 1e-12);  // the fast decision pays for the slow one after it
  EXPECT_EQ(two[1].steps, 4);
  EXPECT_TRUE(two[1].done);
  EXPECT_NEAR(two[2].reward, 0.3, 1e-12);
  EXPECT_NEAR(two[2].slow_calls, 1.0, 1e-12);
  EXPECT_EQ(two[2].steps, 1);
  EXPECT_TRUE(two[2].done);
  // Priced: 0.262 - 0.5 * 1 and 0.4187 - 0.5 * 0.729.
  EXPECT_NEAR(PricedReward(two[0], 0.5), 0.262 - 0.5, 1e-12);
  EXPECT_NEAR(PricedReward(two[1], 0.5), 0.4187 - 0.3645, 1e-12);
}

TEST(NStepTransitions, MonteCarloRunsToTheEndAndOneStepIsTheIdentity) {
  const std::vector<Transition> mc = NStepTransitions(ThreeDecisions(), 0, 0.9);
  ASSERT_EQ(mc.size(), 3u);
  EXPECT_NEAR(mc[0].reward, 0.1 + 0.81 * 0.2 + std::pow(0.9, 5) * 0.3, 1e-12);
  EXPECT_NEAR(mc[0].slow_calls, 1 + std::pow(0.9, 5), 1e-12);
  EXPECT_EQ(mc[0].steps, 6);
  for (const Transition& t : mc) EXPECT_TRUE(t.done);
  EXPECT_NEAR(mc[1].reward, 0.2 + 0.729 * 0.3, 1e-12);
  // A window past the end is Monte-Carlo too.
  EXPECT_NEAR(NStepTransitions(ThreeDecisions(), 7, 0.9)[0].reward, mc[0].reward, 1e-15);
  const std::vector<Transition> one = NStepTransitions(ThreeDecisions(), 1, 0.9), original = ThreeDecisions();
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(one[k].reward, original[k].reward);
    EXPECT_DOUBLE_EQ(one[k].SlowCalls(), original[k].SlowCalls());
    EXPECT_EQ(one[k].steps, original[k].steps);
    EXPECT_EQ(one[k].done, original[k].done);
    EXPECT_DOUBLE_EQ(one[k].next_state[0], original[k].next_state[0]);
  }
  // A one-step transition prices its own action.
  EXPECT_DOUBLE_EQ(PricedReward(original[1], 0.5), 0.2);
  EXPECT_DOUBLE_EQ(PricedReward(original[2], 0.5), 0.3 - 0.5);
}

TEST(PrioritizedReplay, SaveAndLoadKeepTheSlowCalls) {
  ReplayConfig config;
  config.capacity = 8;
  ReplayBuffer buffer(config);
  for (const Transition& t : NStepTransitions(ThreeDecisions(), 2, 0.9)) buffer.Add(t);
  buffer.Add(ThreeDecisions()[0]);  // one-step: slow_calls stays "its own action"
  const std::string path = ems::testing::TempPath("replay_slow_calls.bin");
  buffer.Save(path);
  ReplayBuffer loaded(config);
  loaded.Load(path);
  ASSERT_EQ(loaded.size(), 4);
  EXPECT_DOUBLE_EQ(loaded.at(1).slow_calls, buffer.at(1).slow_calls);
  EXPECT_NEAR(loaded.at(1).slow_calls, 0.729, 1e-12);
  EXPECT_DOUBLE_EQ(loaded.at(3).slow_calls, -1);
  EXPECT_DOUBLE_EQ(loaded.at(3).SlowCalls(), 1);
  EXPECT_EQ(loaded.at(0).steps, 5);
}

}  // namespace
}  // namespace ems::learning::rl
