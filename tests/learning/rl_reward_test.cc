// Known answers for the switcher's reward: R = +-r spread as R / T per tick, a cost
// per slow call and per idle tick, and with gamma = 1 the return (and the learned Q) from a decision at
// tick t is R (T - t) / T.
#include <gtest/gtest.h>

#include "learning/rl/iql.h"
#include "learning/rl/reward.h"

namespace ems::learning::rl {
namespace {

std::vector<DecisionRecord> Decisions(const std::vector<int>& ticks, int max_steps) {
  std::vector<DecisionRecord> decisions;
  for (size_t k = 0; k < ticks.size(); ++k) {
    decisions.push_back(
        {Vector::Constant(1, static_cast<double>(ticks[k]) / max_steps), static_cast<int>(k % 2), ticks[k]});
  }
  return decisions;
}

TEST(SpreadReward, GammaOneReturnIsRTimesRemainingFraction) {
  const std::vector<int> ticks = {0, 5, 6, 7, 12, 19};
  const int steps = 20;
  for (bool success : {true, false}) {
    RewardConfig config;
    config.outcome_reward = 2.0;
    EpisodeOutcome outcome{steps, success, success ? "success" : "timeout", Vector::Ones(1), {}};
    const std::vector<Transition> transitions = EpisodeTransitions(Decisions(ticks, steps), outcome, config);
    ASSERT_EQ(transitions.size(), ticks.size());
    const double big_r = success ? 2.0 : -2.0;
    for (size_t k = 0; k < ticks.size(); ++k) {
      double return_from_k = 0;
      for (size_t j = k; j < transitions.size(); ++j) return_from_k += transitions[j].reward;
      EXPECT_NEAR(return_from_k, big_r * (steps - ticks[k]) / steps, 1e-12) << "decision at tick " << ticks[k];
      EXPECT_EQ(transitions[k].done, k + 1 == ticks.size());
    }
    EXPECT_EQ(transitions[1].steps, 1);
    EXPECT_EQ(transitions.back().steps, 1);
  }
}

TEST(SpreadReward, SlowCallCostAndUnexecutedDecisions) {
  RewardConfig config;
  config.outcome_reward = 1.0;
  config.slow_call_cost = 0.05;
  // The decision at tick 10 comes at the end (T = 10): never executed, dropped.
  const std::vector<Transition> t =
      EpisodeTransitions(Decisions({0, 4, 10}, 10), {10, true, "success", Vector::Ones(1), {}}, config);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_NEAR(t[0].reward, 0.4, 1e-12);         // fast: 4 ticks of 1/10
  EXPECT_NEAR(t[1].reward, 0.6 - 0.05, 1e-12);  // slow: 6 ticks, minus the cost
  EXPECT_TRUE(t[1].done);
  EXPECT_THROW(EpisodeTransitions(Decisions({3, 3}, 10), {10, true, "", Vector(), {}}, config), std::invalid_argument);
}

TEST(SpreadReward, IdleTickCostChargesEachIdleTickToTheDecisionItFallsIn) {
  RewardConfig config;
  config.slow_call_cost = 0.05;
  config.idle_tick_cost = 0.01;
  // Decisions at 0 (fast), 4 (slow), 9 (fast); T = 12. The slow call at 4 idled the arm at
  // 4, 5 and 6; tick 11 idles within the last decision (given out of order).
  EpisodeOutcome outcome{12, true, "success", Vector::Ones(1), {11, 4, 5, 6}};
  const std::vector<Transition> t = EpisodeTransitions(Decisions({0, 4, 9}, 12), outcome, config);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_NEAR(t[0].reward, 4.0 / 12, 1e-12);
  EXPECT_NEAR(t[1].reward, 5.0 / 12 - 0.05 - 3 * 0.01, 1e-12);
  EXPECT_NEAR(t[2].reward, 3.0 / 12 - 0.01, 1e-12);
  config.idle_tick_cost = 0.0;  // the default charges nothing for idling
  EXPECT_NEAR(EpisodeTransitions(Decisions({0, 4, 9}, 12), outcome, config)[1].reward, 5.0 / 12 - 0.05, 1e-12);
  EXPECT_EQ(RewardConfigFromJson(ToJson(RewardConfig{1.0, 0.05, 0.01})).idle_tick_cost, 0.01);
}

TEST(SpreadReward, TickCostChargesEveryTickOfTheDecisionIdleOrNot) {
  RewardConfig config;
  config.tick_cost = 0.002;
  config.idle_tick_cost = 0.01;
  // As above: decisions at 0 (fast, 4 ticks), 4 (slow, 5 ticks, 3 of them idle), 9 (fast,
  // 3 ticks, 1 idle); T = 12.
  EpisodeOutcome outcome{12, true, "success", Vector::Ones(1), {11, 4, 5, 6}};
  const std::vector<Transition> t = EpisodeTransitions(Decisions({0, 4, 9}, 12), outcome, config);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_NEAR(t[0].reward, 4.0 / 12 - 4 * 0.002, 1e-12);
  EXPECT_NEAR(t[1].reward, 5.0 / 12 - 3 * 0.01 - 5 * 0.002, 1e-12);
  EXPECT_NEAR(t[2].reward, 3.0 / 12 - 0.01 - 3 * 0.002, 1e-12);
  // The episode's return is the outcome minus the price of its length: of two successes,
  // the shorter one returns more.
  double sum = 0;
  for (const Transition& x : t) sum += x.reward;
  EXPECT_NEAR(sum, 1.0 - 4 * 0.01 - 12 * 0.002, 1e-12);
  config.idle_tick_cost = 0;
  const EpisodeOutcome longer{20, true, "success", Vector::Ones(1), {}};
  double longer_sum = 0;
  for (const Transition& x : EpisodeTransitions(Decisions({0, 4, 9}, 20), longer, config)) longer_sum += x.reward;
  EXPECT_NEAR(longer_sum, 1.0 - 20 * 0.002, 1e-12);
  RewardConfig parsed = RewardConfigFromJson(nlohmann::json{{"tick_cost", 0.003}});
  EXPECT_EQ(parsed.tick_cost, 0.003);
  EXPECT_EQ(RewardConfigFromJson(ToJson(config)).tick_cost, 0.002);
}

TEST(SpreadReward, IqlWithGammaOneLearnsQEqualToRRemainingFraction) {
  const std::vector<int> ticks = {0, 5, 10, 11, 12, 17, 22, 27};
  const int steps = 30;
  RewardConfig reward;
  reward.outcome_reward = 1.0;
  const std::vector<Transition> episode =
      EpisodeTransitions(Decisions(ticks, steps), {steps, true, "success", Vector::Ones(1), {}}, reward);
  IqlConfig config;
  config.hidden = {32, 32};
  config.gamma = 1.0;
  config.expectile = 0.5;
  config.learning_rate = 1e-3;
  config.polyak = 0.05;
  config.batch_size = 32;
  IqlLearner learner(1, config);
  for (int i = 0; i < 5000; ++i) learner.Update(episode);
  for (size_t k = 0; k < ticks.size(); ++k) {
    const Vector q = learner.QValues(episode[k].state);
    EXPECT_NEAR(q[episode[k].action], static_cast<double>(steps - ticks[k]) / steps, 0.05)
        << "decision at tick " << ticks[k];
  }
}

}  // namespace
}  // namespace ems::learning::rl
