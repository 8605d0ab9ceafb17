#include "analysis/counterfactual.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "learning/rl/dqn.h"
#include "learning/rl/switcher_model.h"
#include "lcmtypes/convert.h"
#include "tests/test_temp.h"

namespace ems::analysis {
namespace {

const std::string kFixtureLog = std::string(EMS_SOURCE_DIR) + "/tests/fixtures/analysis_run/log.lcm";

CounterfactualReport Replay(const std::string& kind, int every_k = 4, int slow_chunk = 5) {
  learning::SwitcherConfig base;
  base.every_k = every_k;
  base.slow_chunk_length = slow_chunk;
  auto switcher = learning::MakeSwitcher(ResolveSwitcherSpec(kind, base));
  return ReplaySwitcher(ReadRunLog(kFixtureLog), *switcher);
}

TEST(ReplaySwitcher, AlwaysSlowDiffersWhereTheLogWentFast) {
  const CounterfactualReport report = Replay("always-slow");
  EXPECT_EQ(report.algorithm, "always-slow");
  EXPECT_EQ(report.boundaries, 13);  // 6 + 5 + 2 logged boundaries
  EXPECT_EQ(report.compared, 13);
  EXPECT_EQ(report.logged_slow, 4);
  EXPECT_EQ(report.replayed_slow, 13);
  EXPECT_EQ(report.differ, 9);
  ASSERT_EQ(report.decisions.size(), 13u);
  EXPECT_EQ(report.decisions[1].tick, 5);  // episode 1's first fast decision
  EXPECT_EQ(report.decisions[1].logged_system, learning::kSystemFast);
  EXPECT_EQ(report.decisions[1].replayed_system, learning::kSystemSlow);
  EXPECT_TRUE(report.decisions[1].state_at_tick);
}

TEST(ReplaySwitcher, EveryKRestartsEachEpisode) {
  // k = 2 with chunk-slots of 1: slow at a boundary 2 or more ticks after the last slow
  // one, from each episode's start. Episode 1's boundaries at ticks 0 5 6 7 8 9 (logged
  // S F F F F S) replay as S S F S F S; episode 2's at 0..4 (all F) as S F S F S;
  // episode 3's at 0 and 5 (S S) as S S.
  const CounterfactualReport report = Replay("every-k", 2, 1);
  EXPECT_EQ(report.algorithm, "every-2");
  EXPECT_EQ(report.differ, 2 + 3 + 0);
  const nlohmann::json json = ToJson(report);
  EXPECT_EQ(json["differ"].get<int>(), 5);
  EXPECT_EQ(json["decisions"].size(), 13u);
}

TEST(ResolveSwitcherSpec, KindNamesAndModelFolders) {
  learning::SwitcherConfig base;
  base.every_k = 3;
  const learning::SwitcherConfig config = ResolveSwitcherSpec("every-k", base);
  EXPECT_EQ(config.kind, "every-k");
  EXPECT_EQ(config.every_k, 3);
  EXPECT_THROW(learning::MakeSwitcher(ResolveSwitcherSpec("no-such-kind", base)), std::invalid_argument);

  const std::filesystem::path dir = std::filesystem::path(ems::testing::TempPath("switcher"));
  std::filesystem::create_directories(dir);
  try {
    ResolveSwitcherSpec(dir.string(), base);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("manifest.json"), std::string::npos);
  }
  std::ofstream(dir / "manifest.json") << R"({"format": "ems-switcher-1"})";
  try {
    ResolveSwitcherSpec(dir.string(), base);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("\"algorithm\""), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST(ReplaySwitcher, ATrainedSwitcherFolderPlugsInThroughTheRegistry) {
  // An (untrained, seeded) DQN switcher folder as ems train switcher writes it.
  const std::filesystem::path dir = std::filesystem::path(ems::testing::TempPath("cf_dqn"));
  std::filesystem::remove_all(dir);
  learning::rl::SwitcherManifest manifest;
  manifest.algorithm = "dqn";
  learning::rl::DqnLearner learner(learning::rl::kSwitcherStateDim, learning::rl::DqnConfig());
  manifest.config = learning::rl::ToJson(learner.config());
  learning::rl::WriteSwitcherModel(dir.string(), manifest, learner.WeightsJson());

  const learning::SwitcherConfig config = ResolveSwitcherSpec(dir.string(), {});
  EXPECT_EQ(config.kind, "dqn");
  EXPECT_EQ(config.model_dir, dir.string());
  const RunLog log = ReadRunLog(kFixtureLog);
  auto first = learning::MakeSwitcher(config);
  const CounterfactualReport report = ReplaySwitcher(log, *first);
  EXPECT_EQ(report.boundaries, 13);
  for (const CounterfactualDecision& d : report.decisions) {
    ASSERT_EQ(d.q_values.size(), 2u);  // the predicted values, per system
    EXPECT_EQ(d.replayed_system, d.q_values[1] > d.q_values[0] ? learning::kSystemSlow : learning::kSystemFast);
  }
  auto second = learning::MakeSwitcher(config);
  EXPECT_EQ(ToJson(ReplaySwitcher(log, *second)), ToJson(report));  // deterministic
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace ems::analysis
