// The switcher state's derived features (arm1, held, since_slow, slow_calls, task) and the
// layouts that name them: known values, the history of slow calls, names that round
// trip and bad names that are errors; models and logs in a layout with extras.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "lcmtypes/channels.h"
#include "ems/episode_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "learning/rl/switcher_model.h"
#include "learning/rl/switcher_state.h"
#include "robot/arm_model.h"
#include "learning/rl/transition_log.h"
#include "learning/switcher.h"
#include "lcmtypes/convert.h"
#include "tests/logger/test_log_writer.h"
#include "tests/test_temp.h"

namespace ems::learning::rl {
namespace {

robot::ArmState Fingers(double each_m) {
  robot::ArmState s;
  s.ee_position_m = Eigen::Vector3d(0.0, 0.0, 1.0);
  s.finger_left_m = s.finger_right_m = each_m;
  s.gripper_closed = each_m < 0.035;  // the state estimator's default threshold
  return s;
}

std::string ErrorOf(const std::vector<std::string>& names) {
  try {
    SwitcherStateLayout::FromFeatureNames(names);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

TEST(SwitcherState, HeldIsOneOnlyWhenTheGripperIsClosedOnSomething) {
  const SwitcherStateLayout layout({"held"});
  ASSERT_EQ(layout.dim(), kSwitcherStateDim + 1);
  EXPECT_EQ(layout.names().back(), "held");
  const SwitcherContext context;
  EXPECT_EQ(layout.Raw(Fingers(0.022), context)[kSwitcherStateDim], 1.0);  // closed on a 4.4 cm cube
  EXPECT_EQ(layout.Raw(Fingers(0.001), context)[kSwitcherStateDim], 0.0);  // closed on nothing
  EXPECT_EQ(layout.Raw(Fingers(0.04), context)[kSwitcherStateDim], 0.0);   // open
  // The base features are the base layout's, unchanged.
  const Vector base = RawSwitcherState(Fingers(0.022), 0, 0, -1);
  EXPECT_TRUE(layout.Raw(Fingers(0.022), context).head(kSwitcherStateDim).isApprox(base));
}

// A second arm, unlike the first in every feature the layout reads.
robot::ArmState SecondArm() {
  robot::ArmState s;
  s.ee_position_m = Eigen::Vector3d(0.1, -0.25, 0.9);
  s.ee_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  s.ee_linear_velocity_m_s = Eigen::Vector3d(0.2, 0.0, -0.1);
  s.ee_angular_velocity_rad_s = Eigen::Vector3d(0.0, 0.3, 0.0);
  s.finger_left_m = s.finger_right_m = 0.02;
  s.gripper_closed = true;
  for (int i = 0; i < 7; ++i) s.joints_rad[i] = 0.1 * (i + 1);
  return s;
}

TEST(SwitcherState, TheArm1GroupIsTheSecondArmsFeaturesAndItsHeld) {
  const SwitcherStateLayout layout({"held", "arm1"});
  ASSERT_EQ(layout.extras(), (std::vector<std::string>{"arm1", "held"}));
  ASSERT_EQ(layout.dim(), kSwitcherStateDim + kArmFeatures + 2);
  EXPECT_EQ(layout.num_arms(), 2);
  EXPECT_EQ(layout.names()[kSwitcherStateDim], "arm1_ee_x");
  EXPECT_EQ(layout.names()[kSwitcherStateDim + kArmFeatures - 1], "arm1_q7");
  EXPECT_EQ(layout.names()[kSwitcherStateDim + kArmFeatures], "held");
  EXPECT_EQ(layout.names().back(), "arm1_held");
  SwitcherContext context;
  context.tick = 10;
  context.max_steps = 400;
  context.previous_system = 1;
  const robot::ArmState left = Fingers(0.04), right = SecondArm();
  const Vector x = layout.Raw({left, right}, context);
  // The base features are the first arm's with the episode's progress and system.
  EXPECT_TRUE(x.head(kSwitcherStateDim).isApprox(RawSwitcherState(left, 10, 400, 1)));
  // The second arm's, by hand: position, the rotation's first column, velocities, fingers, joints.
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 0], 0.1);
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 1], -0.25);
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 2], 0.9);
  EXPECT_NEAR(x[kSwitcherStateDim + 3], std::cos(0.5), 1e-12);
  EXPECT_NEAR(x[kSwitcherStateDim + 4], std::sin(0.5), 1e-12);
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 9], 0.2);
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 13], 0.3);
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 15], 0.02);
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 17], 1.0);         // gripper closed
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 24], 0.7);         // q7
  EXPECT_EQ(x[kSwitcherStateDim + kArmFeatures], 0.0);      // the left hand is open
  EXPECT_EQ(x[kSwitcherStateDim + kArmFeatures + 1], 1.0);  // the right one holds a bowl
  // The arms must be the layout's: one arm for a two-arm layout, two for a one-arm one.
  EXPECT_THROW(layout.Raw(left, context), std::invalid_argument);
  EXPECT_THROW(SwitcherStateLayout({"held"}).Raw({left, right}, context), std::invalid_argument);
  // The names round trip; arm1_held without arm1 is no layout.
  EXPECT_EQ(SwitcherStateLayout::FromFeatureNames(layout.names()).names(), layout.names());
  std::vector<std::string> one_arm_held = SwitcherStateNames();
  one_arm_held.insert(one_arm_held.end(), {"held", "arm1_held"});
  EXPECT_NE(ErrorOf(one_arm_held).find("unknown feature 'arm1_held'"), std::string::npos) << ErrorOf(one_arm_held);
  // With arm1, held without arm1_held is an incomplete group.
  std::vector<std::string> two_arms_held = SwitcherStateLayout({"arm1"}).names();
  two_arms_held.push_back("held");
  EXPECT_NE(ErrorOf(two_arms_held).find("feature group 'held' is incomplete"), std::string::npos)
      << ErrorOf(two_arms_held);
}

TEST(SwitcherState, EachRobotsJointRangesNormaliseItsJoints) {
  const robot::ArmModel& rm75 = robot::Rm75Arm();
  const StateNormalization n = DefaultStateNormalization("rm75");
  for (int i = 0; i < 7; ++i) {
    EXPECT_DOUBLE_EQ(n.offset[18 + i], 0.5 * (rm75.lower_rad[i] + rm75.upper_rad[i])) << i;
    EXPECT_DOUBLE_EQ(n.scale[18 + i], 0.5 * (rm75.upper_rad[i] - rm75.lower_rad[i])) << i;
  }
  EXPECT_DOUBLE_EQ(n.scale[21], 135 * M_PI / 180);  // its joint 4: +-135 degrees
  EXPECT_NEAR(DefaultStateNormalization("panda").offset[21], 0.5 * (-3.0718 - 0.0698), 1e-12);
  // A model's normalisation names the robot it was made for.
  EXPECT_EQ(RobotOfNormalization(n), "rm75");
  EXPECT_EQ(RobotOfNormalization(DefaultStateNormalization()), "panda");
  StateNormalization other = n;
  other.scale[24] = 1.0;
  EXPECT_EQ(RobotOfNormalization(other), "");
  EXPECT_THROW(DefaultStateNormalization("ur5"), std::invalid_argument);
  EXPECT_THROW(SwitcherStateLayout({"held"}, "ur5"), std::invalid_argument);
  // The second arm is normalised as the first; the derived features to [-1, 1].
  const StateNormalization two = SwitcherStateLayout({"arm1", "held"}, "rm75").DefaultNormalization();
  ASSERT_EQ(two.offset.size(), kSwitcherStateDim + kArmFeatures + 2);
  EXPECT_TRUE(two.offset.segment(kSwitcherStateDim, kArmFeatures).isApprox(n.offset.head(kArmFeatures)));
  EXPECT_TRUE(two.scale.segment(kSwitcherStateDim, kArmFeatures).isApprox(n.scale.head(kArmFeatures)));
  EXPECT_DOUBLE_EQ(two.offset[kSwitcherStateDim + kArmFeatures + 1], 0.5);
  // A two-arm switcher decides on both arms' states.
  SwitcherManifest manifest;
  manifest.features = SwitcherStateLayout({"arm1"}, "rm75").names();
  manifest.normalization = SwitcherStateLayout({"arm1"}, "rm75").DefaultNormalization();
  EXPECT_EQ(manifest.layout().num_arms(), 2);
}

TEST(SwitcherState, SinceSlowAndSlowCallsFollowTheEpisodesSlowCalls) {
  const SwitcherStateLayout layout({"slow_calls", "since_slow"});  // any order: stored in the canonical one
  ASSERT_EQ(layout.extras(), (std::vector<std::string>{"since_slow", "slow_calls"}));
  const int since = kSwitcherStateDim, calls = kSwitcherStateDim + 1;
  SwitcherHistory history;
  const robot::ArmState s = Fingers(0.04);
  // Before any slow call: ticks since the episode's start.
  Vector x = layout.Raw(s, history.Context(0, 200, -1, 0));
  EXPECT_DOUBLE_EQ(x[since], 0.0);
  EXPECT_DOUBLE_EQ(x[calls], 0.0);
  history.Record(0, 0);  // fast at 0
  x = layout.Raw(s, history.Context(4, 200, 0, 0));
  EXPECT_DOUBLE_EQ(x[since], 0.04);
  history.Record(1, 4);  // slow at 4 and at 13
  history.Record(0, 9);
  history.Record(1, 13);
  x = layout.Raw(s, history.Context(18, 200, 1, 0));
  EXPECT_DOUBLE_EQ(x[since], 0.05);  // 5 ticks / 100
  EXPECT_DOUBLE_EQ(x[calls], 0.1);   // 2 calls / 20
  // Both saturate at 1.
  for (int tick = 20; tick < 500; tick += 20) history.Record(1, tick);
  x = layout.Raw(s, history.Context(700, 800, 1, 0));
  EXPECT_DOUBLE_EQ(x[since], 1.0);
  EXPECT_DOUBLE_EQ(x[calls], 1.0);
  history.Reset();
  x = layout.Raw(s, history.Context(30, 200, -1, 0));
  EXPECT_DOUBLE_EQ(x[since], 0.3);
  EXPECT_DOUBLE_EQ(x[calls], 0.0);
}

TEST(SwitcherState, TaskIsAOneHotOfItsIndex) {
  const SwitcherStateLayout layout({"task"});
  ASSERT_EQ(layout.dim(), kSwitcherStateDim + kTaskSlots);
  SwitcherContext context;
  context.task_index = 3;
  const Vector x = layout.Raw(Fingers(0.04), context);
  for (int i = 0; i < kTaskSlots; ++i) EXPECT_EQ(x[kSwitcherStateDim + i], i == 3 ? 1.0 : 0.0) << i;
  for (const int unknown : {-1, kTaskSlots}) {
    context.task_index = unknown;
    EXPECT_EQ(layout.Raw(Fingers(0.04), context).tail(kTaskSlots).sum(), 0.0) << unknown;
  }
}

TEST(SwitcherState, DerivedFeaturesAreNormalisedToPlusMinusOne) {
  const SwitcherStateLayout layout({"held", "since_slow", "slow_calls", "task"});
  const StateNormalization n = layout.DefaultNormalization();
  ASSERT_EQ(n.offset.size(), layout.dim());
  EXPECT_TRUE(n.offset.head(kSwitcherStateDim).isApprox(DefaultStateNormalization().offset));
  SwitcherContext context;
  context.task_index = 0;
  const Vector x = layout.Normalized(Fingers(0.022), context, n);
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim], 1.0);       // held
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 1], -1.0);  // since_slow 0
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 3], 1.0);   // task_0
  EXPECT_DOUBLE_EQ(x[kSwitcherStateDim + 4], -1.0);  // task_1
  EXPECT_THROW(layout.Normalized(Fingers(0.022), context, DefaultStateNormalization()), std::invalid_argument);
}

TEST(SwitcherStateLayout, FeatureNamesRoundTripAndBadOnesAreErrors) {
  const SwitcherStateLayout layout({"task", "held"});
  EXPECT_EQ(layout.names()[kSwitcherStateDim], "held");
  EXPECT_EQ(layout.names()[kSwitcherStateDim + 1], "task_0");
  EXPECT_EQ(SwitcherStateLayout::FromFeatureNames(layout.names()).extras(), (std::vector<std::string>{"held", "task"}));
  EXPECT_EQ(SwitcherStateLayout::FromFeatureNames(SwitcherStateNames()).dim(), kSwitcherStateDim);
  EXPECT_THROW(SwitcherStateLayout({"gripper_force"}), std::invalid_argument);
  EXPECT_THROW(SwitcherStateLayout({"held", "held"}), std::invalid_argument);
  std::vector<std::string> names = layout.names();
  names.pop_back();  // task_9 missing
  EXPECT_NE(ErrorOf(names).find("'task' is incomplete"), std::string::npos) << ErrorOf(names);
  names = SwitcherStateNames();
  names.push_back("wrist_torque");
  EXPECT_NE(ErrorOf(names).find("unknown feature 'wrist_torque'"), std::string::npos) << ErrorOf(names);
  names = SwitcherStateNames();
  names[0] = "ee_position_x";
  EXPECT_NE(ErrorOf(names).find("base features"), std::string::npos) << ErrorOf(names);
}

// A dqn model folder in a layout with extras: the switcher builds that state, its
// since_slow and slow_calls from its own decisions of the episode. A linear Q whose
// slow value is since_slow's normalised value + 0.85 calls slow once 10 ticks have
// passed since the last slow call: with boundaries every 5 ticks, F F S F S F S ...
// (a switcher that did not record its slow calls would call slow at every boundary
// from tick 10 on).
TEST(SwitcherStateLayout, AModelWithExtraFeaturesSeesItsOwnSlowCalls) {
  const std::string dir = ems::testing::TempPath("rl_state_model");
  std::filesystem::remove_all(dir);
  const SwitcherStateLayout layout({"since_slow", "slow_calls"});
  DqnConfig config;
  config.hidden = {};
  config.dueling = false;
  config.noisy = false;
  DqnLearner learner(layout.dim(), config);
  nlohmann::json weights = learner.WeightsJson();
  nlohmann::json& layer = weights["q"]["layers"][0];
  ASSERT_EQ(layer["weight_mu"]["rows"], 2);
  ASSERT_EQ(layer["weight_mu"]["cols"], layout.dim());
  std::vector<double> w(2 * layout.dim(), 0.0);
  w[layout.dim() + kSwitcherStateDim] = 1.0;  // slow row, since_slow column
  layer["weight_mu"]["values"] = w;
  layer["bias_mu"]["values"] = {0.0, 0.85};
  SwitcherManifest manifest;
  manifest.algorithm = "dqn";
  manifest.features = layout.names();
  manifest.normalization = layout.DefaultNormalization();
  manifest.config = ToJson(learner.config());
  WriteSwitcherModel(dir, manifest, weights);
  SwitcherConfig switcher_config;
  switcher_config.kind = "dqn";
  switcher_config.model_dir = dir;
  auto switcher = MakeSwitcher(switcher_config);
  for (int episode = 0; episode < 2; ++episode) {  // the history restarts with each episode
    switcher->StartEpisode();
    std::string systems;
    int last_slow = -1, slow_calls = 0;
    for (int tick = 0; tick < 40; tick += 5) {
      SwitchInput input;
      input.tick = tick;
      input.max_steps = 200;
      input.state = Fingers(0.04);
      const SwitchOutput out = switcher->Decide(input);
      ASSERT_EQ(out.state.size(), static_cast<size_t>(layout.dim()));
      const double since = (tick - (last_slow < 0 ? 0 : last_slow)) / 100.0, calls = slow_calls / 20.0;
      EXPECT_FLOAT_EQ(out.state[kSwitcherStateDim], static_cast<float>((since - 0.5) / 0.5)) << tick;
      EXPECT_FLOAT_EQ(out.state[kSwitcherStateDim + 1], static_cast<float>((calls - 0.5) / 0.5)) << tick;
      if (out.system == kSystemSlow) last_slow = tick, ++slow_calls;
      systems += out.system == kSystemSlow ? 'S' : 'F';
    }
    EXPECT_EQ(systems, "FFSFSFSF") << "episode " << episode;
  }
}

// A decision re-opened at a tick already decided (a respawned fuser's new decision id)
// is not another slow call: the history counts the first decision at each tick, as the
// log's transitions do.
TEST(SwitcherState, ASecondDecisionAtATickIsNotCountedAgain) {
  SwitcherHistory history;
  history.Record(1, 10);
  history.Record(1, 10);
  history.Record(0, 12);
  history.Record(1, 12);  // the tick's first decision was fast
  const SwitcherContext c = history.Context(20, 200, 1, 0);
  EXPECT_EQ(c.slow_calls, 1);
  EXPECT_EQ(c.ticks_since_slow, 10);
}

// Transitions read from a log in a layout with slow_calls: the column counts the
// episode's logged slow decisions before each boundary; the file names its features.
TEST(SwitcherStateLayout, LogTransitionsCountTheLoggedSlowCalls) {
  const std::string dir = ems::testing::TempPath("rl_state_log");
  std::filesystem::create_directories(dir);
  const std::string log_path = dir + "/log.lcm", h5_path = dir + "/transitions.h5";
  {
    ems::testing::TestLogWriter log(log_path);
    task_t task{};
    task.episode_id = 1;
    task.task_name = "red_cube_on_plate";
    task.task_index = 2;
    task.max_steps = 40;
    log.Write(ems::channels::kTask, task);
    const int8_t systems[] = {1, 1, 0, 1};  // at ticks 0, 5, 10, 15
    for (int tick = 0; tick < 20; ++tick) {
      log.Write(ems::channels::kRobotState, ToMessage(Fingers(0.04), 1, tick, tick * 50000));
      if (tick % 5 == 0) {
        switch_decision_t d{};
        d.episode_id = 1;
        d.tick = tick;
        d.decision_id = tick / 5 + 1;
        d.system = systems[tick / 5];
        d.previous_system = tick == 0 ? -1 : systems[tick / 5 - 1];
        d.algorithm = "test";
        log.Write(ems::channels::kSwitchDecision, d);
      }
    }
    episode_t end{};
    end.episode_id = 1;
    end.event = episode_t::EVENT_END;
    end.steps = 20;
    end.success = true;
    end.reason = "success";
    log.Write(ems::channels::kEpisode, end);
  }
  const SwitcherStateLayout layout({"slow_calls", "task"});
  const LogTransitions read = ReadLogTransitions(log_path, "run", RewardConfig(), layout);
  ASSERT_EQ(read.episodes.size(), 1u);
  const std::vector<Transition>& t = read.episodes[0].transitions;
  ASSERT_EQ(t.size(), 4u);
  const double calls_before[] = {0, 1, 2, 2};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(t[i].state[kSwitcherStateDim], (calls_before[i] / 20 - 0.5) / 0.5) << i;
    EXPECT_DOUBLE_EQ(t[i].state[kSwitcherStateDim + 1 + 2], 1.0) << i;  // task_2
  }
  WriteD4rlHdf5(h5_path, read.episodes, RewardConfig(), layout);
  const D4rlData back = ReadD4rlHdf5(h5_path);
  EXPECT_EQ(back.layout.names(), layout.names());
  ASSERT_EQ(back.transitions.size(), 4u);
  EXPECT_TRUE(back.transitions[2].state.isApprox(t[2].state.cast<float>().cast<double>()));
  // A file's transitions must have the layout's width.
  EXPECT_THROW(WriteD4rlHdf5(h5_path, read.episodes, RewardConfig()), std::invalid_argument);
}

TEST(SwitcherStateLayout, TwoArmLogTransitionsHoldBothArmsAndTheRobotsNormalisation) {
  const std::string dir = ems::testing::TempPath("rl_state_two_arms");
  std::filesystem::create_directories(dir);
  const std::string log_path = dir + "/log.lcm", h5_path = dir + "/transitions.h5";
  {
    ems::testing::TestLogWriter log(log_path);
    task_t task{};
    task.episode_id = 1;
    task.task_name = "stack_bowls_two";
    task.max_steps = 400;
    log.Write(ems::channels::kTask, task);
    for (int tick = 0; tick < 10; ++tick) {
      log.Write(ems::channels::kRobotState, ToMessage({Fingers(0.04), SecondArm()}, 1, tick, tick * 50000));
      if (tick % 5 == 0) {
        switch_decision_t d{};
        d.episode_id = 1;
        d.tick = tick;
        d.decision_id = tick / 5 + 1;
        d.system = tick == 0 ? 1 : 0;
        d.previous_system = tick == 0 ? -1 : 1;
        d.algorithm = "test";
        log.Write(ems::channels::kSwitchDecision, d);
      }
    }
    episode_t end{};
    end.episode_id = 1;
    end.event = episode_t::EVENT_END;
    end.steps = 10;
    end.success = true;
    end.reason = "success";
    log.Write(ems::channels::kEpisode, end);
  }
  const SwitcherStateLayout layout({"arm1", "held"}, "rm75");
  const LogTransitions read = ReadLogTransitions(log_path, "run", RewardConfig(), layout);
  ASSERT_EQ(read.episodes.size(), 1u);
  const std::vector<Transition>& t = read.episodes[0].transitions;
  ASSERT_EQ(t.size(), 2u);
  const StateNormalization n = layout.DefaultNormalization();
  SwitcherContext context;
  context.tick = 5;
  context.max_steps = 400;
  context.previous_system = 1;
  EXPECT_TRUE(t[1].state.isApprox(layout.Normalized({Fingers(0.04), SecondArm()}, context, n)));
  // By hand: the right arm's q7 of 0.7 rad over the RM75's +-360 degrees; its held bowl.
  EXPECT_DOUBLE_EQ(t[1].state[kSwitcherStateDim + 24], 0.7 / (2 * M_PI));
  EXPECT_DOUBLE_EQ(t[1].state[layout.dim() - 1], 1.0);
  WriteD4rlHdf5(h5_path, read.episodes, RewardConfig(), layout);
  const D4rlData back = ReadD4rlHdf5(h5_path);
  EXPECT_EQ(back.layout.num_arms(), 2);
  EXPECT_TRUE(back.normalization.offset.isApprox(n.offset));  // IQL's model keeps the robot's ranges
  EXPECT_TRUE(back.normalization.scale.isApprox(n.scale));
  // A one-arm layout does not read a two-arm log: its episodes are skipped, named.
  const LogTransitions one_arm = ReadLogTransitions(log_path, "run", RewardConfig(), SwitcherStateLayout());
  EXPECT_TRUE(one_arm.episodes.empty());
  ASSERT_EQ(one_arm.skipped.size(), 1u);
  EXPECT_NE(one_arm.skipped[0].find("a layout of 1 arm(s) given a robot state of 2"), std::string::npos)
      << one_arm.skipped[0];
}

}  // namespace
}  // namespace ems::learning::rl
