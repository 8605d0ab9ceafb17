#include <set>

#include <gtest/gtest.h>

#include "sim/task.h"

namespace ems::sim {
namespace {

TEST(TaskRegistry, SpatialSuiteHasTenDistinctTasks) {
  const auto spatial = TasksInSuite("spatial");
  ASSERT_EQ(spatial.size(), 10u);
  std::set<std::string> names, instructions;
  for (const TaskSpec* task : spatial) {
    names.insert(task->name);
    instructions.insert(task->instruction);
    EXPECT_EQ(task->max_steps, 220);
    EXPECT_EQ(task->placements.size(), task->objects.size()) << task->name;
    EXPECT_FALSE(task->goals.empty()) << task->name;
  }
  EXPECT_EQ(names.size(), 10u);
  EXPECT_EQ(instructions.size(), 10u);
}

TEST(TaskRegistry, UnknownTaskNamesTheKnownOnes) {
  try {
    FindTask("make_coffee");
    FAIL();
  } catch (const std::invalid_argument& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("make_coffee"), std::string::npos);
    EXPECT_NE(message.find("red_cube_on_plate"), std::string::npos);
  }
}

}  // namespace
}  // namespace ems::sim
