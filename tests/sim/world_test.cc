#include "sim/world.h"

#include <cmath>

#include <gtest/gtest.h>

namespace ems::sim {
namespace {

std::vector<double> Qpos(const World& world) {
  return std::vector<double>(world.data().qpos, world.data().qpos + world.model().nq);
}

TEST(World, ResetIsDeterministicPerSeed) {
  World first(FindTask("red_cube_on_plate"));
  World second(FindTask("red_cube_on_plate"));
  first.Reset(42);
  second.Reset(7);
  second.Reset(42);
  EXPECT_EQ(Qpos(first), Qpos(second));  // bit-identical
  second.Reset(43);
  EXPECT_NE(Qpos(first), Qpos(second));
  EXPECT_EQ(first.tick(), 0);
  EXPECT_DOUBLE_EQ(first.time_s(), 0.0);
}

TEST(World, StepAdvancesOneControlPeriod) {
  World world(FindTask("red_cube_on_plate"));
  world.Reset(1);
  const ArmTargets hold{world.ArmJoints(), world.FingerOpening()};
  world.Step(hold);
  world.Step(hold);
  EXPECT_EQ(world.tick(), 2);
  EXPECT_NEAR(world.time_s(), 0.1, 1e-9);
  EXPECT_NEAR(world.model().opt.timestep, 0.0025, 1e-12);
}

TEST(World, RejectsNonFiniteTargets) {
  World world(FindTask("red_cube_on_plate"));
  ArmTargets bad{world.ArmJoints(), 0.02};
  bad.joints_rad[3] = std::nan("");
  EXPECT_THROW(world.Step(bad), std::invalid_argument);
  EXPECT_EQ(world.tick(), 0);
}

TEST(World, ObjectsStartRestingOnTheTableWithoutOverlap) {
  for (const TaskSpec& task : AllTasks()) {
    World world(task);
    for (uint64_t seed = 0; seed < 5; ++seed) {
      world.Reset(seed);
      for (const ObjectSpec& object : task.objects) {
        const ObjectState state = world.Object(object.name);
        EXPECT_LT(state.linear_velocity_m_s.norm(), 0.05) << task.name << " " << object.name << " seed " << seed;
        EXPECT_GT(state.position_m.z(), kTableTopZ_m) << task.name << " " << object.name;
        EXPECT_LT(state.position_m.z(), kTableTopZ_m + 0.1) << task.name << " " << object.name;
      }
      EXPECT_FALSE(world.Succeeded()) << task.name << " succeeds at reset with seed " << seed;
    }
  }
}

TEST(World, BadModelNamesAreClearErrors) {
  TaskSpec task = FindTask("red_cube_on_plate");
  task.goals = {{"red_cube", "teapot"}};
  try {
    World world(task);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("teapot"), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace ems::sim
