// A tiny online DQN run through `ems train switcher --algo dqn`: real process sets
// (expert in both slots) whose switcher learns as it acts, then a resume. Needs the
// private network namespace of ./ems test.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "ems/switch_decision_t.hpp"
#include "learning/rl/switcher_model.h"
#include "learning/switcher.h"
#include "procs/runtime/launcher/supervisor.h"
#include "procs/runtime/node/channels.h"
#include "tests/rig/rig_test_util.h"

namespace ems::rig_test {
namespace {

int CurveRows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  int rows = -1;
  while (std::getline(in, line)) ++rows;
  return rows;
}

int Train(const std::string& experiment, const std::string& out, int episodes, bool resume) {
  std::vector<std::string> argv = {std::string(EMS_BIN_DIR) + "/ems_train_switcher",
                                   "--algo",
                                   "dqn",
                                   experiment,
                                   "--episodes",
                                   std::to_string(episodes),
                                   "--out",
                                   out};
  if (resume) argv.push_back("--resume");
  setenv("EMS_ROOT", EMS_SOURCE_DIR, 1);
  return launcher::WaitForExit(launcher::SpawnCommand(argv, out + ".out"));
}

TEST(OnlineDqnRun, SwitcherLearnsAsItActsAndResumes) {
  ASSERT_TRUE(InPrivateNetwork()) << "multi-process LCM tests must run in a private network namespace (./ems test)";
  const std::string dir = FreshRunDir("rl_online");
  std::filesystem::create_directories(dir);
  const std::string experiment = dir + "/online.yaml";
  std::ofstream(experiment) << "experiment: rl_online_test\n"
                               "tasks: [red_cube_on_plate, bottle_in_basket]\n"
                               "render: {enabled: false}\n"
                               "slow_policy: {kind: expert, executable: 5, redundant: 1}\n"
                               "fast_policy: {kind: expert, executable: 1, redundant: 0}\n";
  const std::string config = dir + "/dqn.json";
  std::ofstream(config) << R"({"dqn": {"learning_starts": 4, "batch_size": 16}, "checkpoint_every": 1})";
  const std::string out = dir + "/switcher";
  std::vector<std::string> argv = {std::string(EMS_BIN_DIR) + "/ems_train_switcher",
                                   "--algo",
                                   "dqn",
                                   experiment,
                                   "--episodes",
                                   "2",
                                   "--out",
                                   out,
                                   "--config",
                                   config};
  setenv("EMS_ROOT", EMS_SOURCE_DIR, 1);
  ASSERT_EQ(launcher::WaitForExit(launcher::SpawnCommand(argv, dir + "/train1.out")), 0)
      << ReadFile(dir + "/train1.out");
  EXPECT_EQ(CurveRows(out + "/learning_curve.csv"), 2) << ReadFile(out + "/learning_curve.csv");
  EXPECT_TRUE(std::filesystem::exists(out + "/provenance.json"));

  // The run's switcher answered every boundary with Q-values of both systems.
  const std::vector<LoggedEvent> log = ReadLog(out + "/runs/from_episode_0/log.lcm");
  const auto decisions = DecodeAll<switch_decision_t>(log, procs::channels::kSwitchDecision);
  ASSERT_FALSE(decisions.empty());
  for (const switch_decision_t& d : decisions) {
    EXPECT_EQ(d.algorithm, "dqn-online");
    EXPECT_EQ(d.num_q, 2);
    EXPECT_EQ(d.state_dim, learning::rl::kSwitcherStateDim);
  }
  // Without --resume an existing checkpoint is an error; with it training continues.
  EXPECT_EQ(Train(experiment, out, 4, false), 2);
  ASSERT_EQ(Train(experiment, out, 4, true), 0) << ReadFile(out + ".out");
  EXPECT_EQ(CurveRows(out + "/learning_curve.csv"), 4);
  // The exported model is a dqn model folder the registry loads.
  learning::SwitcherConfig trained;
  trained.kind = "dqn";
  trained.model_dir = out;
  EXPECT_NO_THROW(learning::MakeSwitcher(trained));
}

}  // namespace
}  // namespace ems::rig_test
