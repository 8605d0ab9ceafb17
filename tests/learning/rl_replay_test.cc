// Known answers for the sum tree and proportional prioritized replay.
#include <cmath>

#include <gtest/gtest.h>

#include "learning/rl/replay.h"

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
  EXPECT_EQ(tree.Find(3.0), 2);   // at the total: the last positive leaf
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

}  // namespace
}  // namespace ems::learning::rl
