// The trade-off frontier of several runs: families from the switcher kind, slow share,
// the fixed schedules' success at a learned switcher's share, and the figure's file.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "analysis/frontier.h"
#include "analysis/success_rate.h"
#include "tests/test_temp.h"

namespace ems::analysis {
namespace {

RunAnalysis RunOf(const std::string& label, const std::string& switcher, double parameter, int successes,
                  long long n_slow, long long n_fast) {
  RunAnalysis run;
  run.label = label;
  run.clock = "lockstep";
  run.switcher = switcher;
  run.switcher_parameter = parameter;
  run.overall.trials = 100;
  run.overall.successes = successes;
  run.overall.success_rate = successes / 100.0;
  run.overall.wilson95 = WilsonInterval(successes, 100);
  run.overall.n_slow = n_slow;
  run.overall.n_fast = n_fast;
  if (n_fast > 0) run.overall.rho_sw = static_cast<double>(n_slow) / static_cast<double>(n_fast);
  return run;
}

TEST(Frontier, PlacesEachRunAndReadsTheFixedSchedulesAtALearnedSwitchersShare) {
  const std::vector<RunAnalysis> runs = {
      RunOf("S1", "always-fast", 0, 20, 0, 1000),   RunOf("every-4", "every-k", 4, 60, 250, 750),
      RunOf("every-2", "every-k", 2, 80, 500, 500), RunOf("S2", "always-slow", 0, 90, 1000, 0),
      RunOf("EMS-DQN", "dqn", 0, 85, 375, 625),     RunOf("random", "random", 0.1, 30, 100, 900)};
  const std::vector<FrontierPoint> points = Frontier(runs);
  ASSERT_EQ(points.size(), 6u);
  EXPECT_EQ(points[0].family, "S1 only");
  EXPECT_EQ(points[1].family, "fixed every-k");
  EXPECT_EQ(points[1].parameter, 4);
  EXPECT_EQ(points[3].family, "S2 only");
  EXPECT_EQ(points[4].family, "EMS-DQN");
  EXPECT_DOUBLE_EQ(points[1].slow_share, 0.25);
  EXPECT_DOUBLE_EQ(points[3].slow_share, 1.0);
  EXPECT_FALSE(points[3].rho_sw.has_value());  // no fast actions: rho_sw is infinite
  EXPECT_DOUBLE_EQ(*points[4].rho_sw, 0.6);
  // Fixed runs have no frontier value of their own.
  for (int i : {0, 1, 2, 3}) EXPECT_FALSE(points[i].fixed_frontier_success.has_value()) << i;
  // EMS at share 0.375: halfway between every-4 (0.25, 60 %) and every-2 (0.5, 80 %) -> 70 %.
  ASSERT_TRUE(points[4].fixed_frontier_success.has_value());
  EXPECT_NEAR(*points[4].fixed_frontier_success, 0.70, 1e-12);
  // Random at 0.1: between S1 only (0, 20 %) and every-4 (0.25, 60 %) -> 36 %.
  EXPECT_NEAR(*points[5].fixed_frontier_success, 0.36, 1e-12);
  const nlohmann::json json = ToJson(points);
  EXPECT_EQ(json[3]["rho_sw"], nullptr);
  EXPECT_EQ(json[4]["family"], "EMS-DQN");
  EXPECT_NEAR(json[4]["wilson95"][0].get<double>(), WilsonInterval(85, 100).low, 1e-12);
}

TEST(Frontier, WithoutFixedRunsEitherSideThereIsNoFrontierValue) {
  const std::vector<FrontierPoint> points =
      Frontier({RunOf("every-4", "every-k", 4, 60, 250, 750), RunOf("EMS-DQN", "dqn", 0, 85, 100, 900)});
  EXPECT_FALSE(points[1].fixed_frontier_success.has_value());  // 0.1 is left of every fixed run
}

TEST(Frontier, WritesThePng) {
  const std::string path = ems::testing::TempPath("frontier.png");
  WriteFrontierPng(Frontier({RunOf("S1", "always-fast", 0, 20, 0, 1000), RunOf("S2", "always-slow", 0, 90, 1000, 0)}),
                   path);
  std::ifstream in(path, std::ios::binary);
  std::string signature(8, '\0');
  in.read(signature.data(), 8);
  EXPECT_EQ(signature, std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_THROW(WriteFrontierPng({}, "/nonexistent-dir/frontier.png"), std::runtime_error);
}

EpisodeMetrics Episode(const std::string& task, bool success, long long n_slow, long long n_fast) {
  EpisodeMetrics m;
  m.suite = "spatial";
  m.record.task = task;
  m.record.success = success;
  m.record.reason = success ? "success" : "timeout";
  m.record.steps = static_cast<int>(n_slow + n_fast);
  m.record.n_slow_actions = n_slow;
  m.record.n_fast_actions = n_fast;
  m.failure_class = success ? "success" : "still_trying_at_timeout";
  return m;
}

TEST(CombineByLabel, TheProcessSetsOfOneSystemBecomeOnePoint) {
  RunAnalysis set0 = RunOf("EMS-DQN", "dqn", 0, 0, 0, 0), set1 = set0, other = RunOf("S2", "always-slow", 0, 0, 0, 0);
  set0.dir = "eval/set0";
  set1.dir = "eval/set1";
  set0.episodes = {Episode("a", true, 5, 15), Episode("b", false, 0, 20)};
  set1.episodes = {Episode("a", true, 10, 10)};
  other.episodes = {Episode("a", true, 40, 0)};
  for (RunAnalysis* run : {&set0, &set1, &other}) AggregateGroups(*run);
  const std::vector<RunAnalysis> systems = CombineByLabel({set0, other, set1});
  ASSERT_EQ(systems.size(), 2u);
  EXPECT_EQ(systems[0].label, "EMS-DQN");
  EXPECT_EQ(systems[0].dir, "eval/set0 + eval/set1");
  EXPECT_EQ(systems[0].overall.trials, 3);
  EXPECT_EQ(systems[0].overall.successes, 2);
  EXPECT_EQ(systems[0].overall.n_slow, 15);
  EXPECT_EQ(systems[0].overall.n_fast, 45);
  EXPECT_EQ(systems[0].by_task.at("a").trials, 2);
  EXPECT_EQ(systems[1].overall.trials, 1);
  const std::vector<FrontierPoint> points = Frontier(systems);
  EXPECT_DOUBLE_EQ(points[0].slow_share, 0.25);
  // The same name with another model (identity from config.yaml) is another system.
  RunAnalysis expert = other;
  expert.identity = "slow_policy.kind=expert;";
  EXPECT_EQ(CombineByLabel({other, expert}).size(), 2u);
}

}  // namespace
}  // namespace ems::analysis
