#include <algorithm>
#include <stdexcept>

#include "sim/task.h"

namespace ems::sim {

namespace {

// Max steps per suite as the common LIBERO evaluation uses.
constexpr int kSpatialMaxSteps = 220;

ObjectSpec RedCube() { return {"red_cube", ObjectShape::kCube, {0.85f, 0.15f, 0.12f, 1.0f}, 0.05}; }
ObjectSpec BlueCube() { return {"blue_cube", ObjectShape::kCube, {0.15f, 0.3f, 0.85f, 1.0f}, 0.05}; }
ObjectSpec Bottle() { return {"bottle", ObjectShape::kBottle, {0.95f, 0.8f, 0.1f, 1.0f}, 0.08}; }
ObjectSpec Bowl() { return {"bowl", ObjectShape::kBowl, {0.3f, 0.75f, 0.35f, 1.0f}, 0.3}; }
ObjectSpec Plate() { return {"plate", ObjectShape::kPlate, {0.92f, 0.92f, 0.85f, 1.0f}, 0.3}; }
ObjectSpec Basket() { return {"basket", ObjectShape::kBasket, {0.55f, 0.35f, 0.18f, 1.0f}, 0.5}; }

// The spatial suite: the same six objects on every task, as LIBERO-Spatial keeps its
// objects and varies layout; tasks differ by what goes where and by where things start.
std::vector<ObjectSpec> SpatialObjects() { return {RedCube(), BlueCube(), Bottle(), Bowl(), Plate(), Basket()}; }

// A layout: (x, y) centres for red cube, blue cube, bottle, bowl, plate, basket.
using Layout = std::array<std::array<double, 2>, 6>;

std::vector<Placement> PlacementsFor(const Layout& layout, const std::string& red_cube_on = "") {
  const char* names[6] = {"red_cube", "blue_cube", "bottle", "bowl", "plate", "basket"};
  // Destinations first so small objects are placed around them.
  const int order[6] = {5, 4, 3, 0, 1, 2};
  std::vector<Placement> placements;
  for (int i : order) {
    Placement p;
    p.object = names[i];
    p.center_xy_m = layout[i];
    const bool destination = i >= 3;
    p.half_range_xy_m = destination ? std::array<double, 2>{0.02, 0.03} : std::array<double, 2>{0.03, 0.03};
    p.yaw_range_rad = destination ? 0.3 : 0.6;
    if (i == 0) p.on_top_of = red_cube_on;
    placements.push_back(p);
  }
  return placements;
}

TaskSpec Spatial(const std::string& name, const std::string& instruction, const Layout& layout, std::vector<Goal> goals,
                 const std::string& red_cube_on = "") {
  TaskSpec task;
  task.suite = "spatial";
  task.name = name;
  task.instruction = instruction;
  task.max_steps = kSpatialMaxSteps;
  task.objects = SpatialObjects();
  task.placements = PlacementsFor(layout, red_cube_on);
  task.goals = std::move(goals);
  return task;
}

std::vector<TaskSpec> BuildRegistry() {
  // Table centre is the world origin in xy; the robot base sits at x = -0.5.
  // Layout A: destinations in a back row, small objects in front of them.
  const Layout a = {{{-0.08, -0.15}, {-0.08, 0.0}, {-0.08, 0.15}, {0.15, 0.27}, {0.15, 0.02}, {0.15, -0.25}}};
  // Layout B: destinations in a front row, small objects behind them.
  const Layout b = {{{0.15, 0.15}, {0.15, -0.15}, {0.15, 0.0}, {-0.1, -0.25}, {-0.1, 0.27}, {-0.1, 0.02}}};
  // Layout C: plate and bowl on the left, basket on the right, small objects between.
  const Layout c = {{{-0.1, 0.0}, {0.12, 0.02}, {0.02, -0.08}, {0.15, 0.24}, {-0.12, 0.24}, {0.02, -0.26}}};
  // Layout D: basket in the middle, plate and bowl right, small objects left.
  const Layout d = {{{-0.12, 0.22}, {0.17, 0.22}, {0.05, 0.28}, {0.16, -0.24}, {-0.12, -0.25}, {0.05, 0.0}}};
  std::vector<TaskSpec> tasks = {
      Spatial("red_cube_on_plate", "put the red cube on the plate", a, {{"red_cube", "plate"}}),
      Spatial("blue_cube_in_bowl", "put the blue cube in the bowl", a, {{"blue_cube", "bowl"}}),
      Spatial("bottle_in_basket", "put the bottle in the basket", b, {{"bottle", "basket"}}),
      Spatial("red_cube_in_basket", "put the red cube in the basket", b, {{"red_cube", "basket"}}),
      Spatial("blue_cube_on_plate", "put the blue cube on the plate", c, {{"blue_cube", "plate"}}),
      Spatial("bottle_on_plate", "put the bottle on the plate", c, {{"bottle", "plate"}}),
      Spatial("red_cube_in_bowl", "put the red cube in the bowl", d, {{"red_cube", "bowl"}}),
      Spatial("stack_blue_cube_on_red_cube", "stack the blue cube on the red cube", d, {{"blue_cube", "red_cube"}}),
      Spatial("red_cube_from_plate_to_basket", "move the red cube from the plate to the basket", a,
              {{"red_cube", "basket"}}, "plate"),
      Spatial("bottle_in_bowl", "put the bottle in the bowl", b, {{"bottle", "bowl"}}),
  };
  return tasks;
}

}  // namespace

const ObjectSpec& ObjectOf(const TaskSpec& task, const std::string& name) {
  for (const ObjectSpec& object : task.objects) {
    if (object.name == name) return object;
  }
  throw std::invalid_argument("task '" + task.name + "' has no object '" + name + "'");
}

const std::vector<TaskSpec>& AllTasks() {
  static const std::vector<TaskSpec> tasks = BuildRegistry();
  return tasks;
}

std::vector<std::string> SuiteNames() {
  std::vector<std::string> names;
  for (const TaskSpec& task : AllTasks()) {
    if (std::find(names.begin(), names.end(), task.suite) == names.end()) names.push_back(task.suite);
  }
  return names;
}

std::vector<const TaskSpec*> TasksInSuite(const std::string& suite) {
  std::vector<const TaskSpec*> tasks;
  for (const TaskSpec& task : AllTasks()) {
    if (task.suite == suite) tasks.push_back(&task);
  }
  return tasks;
}

const TaskSpec& FindTask(const std::string& name) {
  for (const TaskSpec& task : AllTasks()) {
    if (task.name == name) return task;
  }
  std::string known;
  for (const TaskSpec& task : AllTasks()) known += (known.empty() ? "" : ", ") + task.name;
  throw std::invalid_argument("unknown task '" + name + "'; registered tasks: " + known);
}

}  // namespace ems::sim
