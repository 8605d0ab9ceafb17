#include "sim/expert.h"

#include <gtest/gtest.h>

#include "sim/rollout.h"

namespace ems::sim {
namespace {

// StepAllTasks: every registered task is solved by the expert on a few seeds.
TEST(Expert, SolvesEveryRegisteredTask) {
  const robot::OscPoseController controller(RobotBaseInWorld());
  for (const TaskSpec& task : AllTasks()) {
    World world(task);
    ExpertPolicy expert;
    for (uint64_t seed = 100; seed < 103; ++seed) {
      const EpisodeOutcome outcome = RunExpertEpisode(world, expert, controller, seed);
      EXPECT_TRUE(outcome.success) << task.name << " seed " << seed << " ended in phase "
                                   << ExpertPolicy::PhaseName(expert.phase());
      EXPECT_LT(outcome.steps, task.max_steps);
    }
  }
}

TEST(Expert, ActionsAreValidOscPoseCommands) {
  World world(FindTask("bottle_in_basket"));
  ExpertPolicy expert;
  world.Reset(5);
  expert.Reset(world, 5);
  const robot::OscPoseController controller(RobotBaseInWorld());
  for (int tick = 0; tick < 40; ++tick) {
    const robot::ArmAction action = expert.Act(world);
    ASSERT_TRUE(action.allFinite());
    EXPECT_LE(action.cwiseAbs().maxCoeff(), 1.0);
    EXPECT_TRUE(action[6] == 1.0 || action[6] == -1.0);
    const robot::ArmCommand command = controller.Command(world.ArmJoints(), action);
    world.Step({command.joints_rad, command.finger_opening_m});
  }
}

TEST(Expert, SeedsChangeTheDemonstration) {
  World world(FindTask("red_cube_on_plate"));
  ExpertPolicy expert;
  world.Reset(9);
  expert.Reset(world, 1);
  const robot::ArmAction first = expert.Act(world);
  expert.Reset(world, 2);
  const robot::ArmAction second = expert.Act(world);
  expert.Reset(world, 1);
  const robot::ArmAction again = expert.Act(world);
  EXPECT_NE(first, second);
  EXPECT_EQ(first, again);
}

}  // namespace
}  // namespace ems::sim
