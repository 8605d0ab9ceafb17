#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/rl/nn.h"
#include "robot/state_estimator.h"

namespace ems::learning::rl {

// The switcher's state s_t: built from the robot state (robot_state_t / ArmState) and
// the boundary only, never from images. 28 features, in this order:
//   ee_x ee_y ee_z                      TCP position, world frame (m)
//   rot_c0_{x,y,z} rot_c1_{x,y,z}       first two columns of the TCP rotation matrix
//                                        (continuous, unlike axis-angle near pi)
//   vel_{x,y,z}                          TCP linear velocity (m/s)
//   angvel_{x,y,z}                       TCP angular velocity (rad/s)
//   finger_left finger_right             finger slides (m, 0 = closed)
//   gripper_closed                       1 when the gripper counts as closed
//   q1..q7                               joint positions (rad)
//   progress                             tick / max_steps of the episode (0 when unknown)
//   prev_fast prev_slow                  one-hot system of the last executed action
//                                        (both 0 at episode start)
// Normalised as (raw - offset) / scale with fixed physical ranges (the workspace
// around the table, velocity and joint limits), so online learning needs no data
// statistics; the manifest of a model stores the offsets and scales it was trained with.
//
// Groups a layout may add after these 28 (SwitcherStateLayout), in this order:
//   arm1_ee_x .. arm1_q7 (group "arm1") the second arm's 25 robot features, as the first
//                        arm's ee_x .. q7 above: a two-arm task's switcher state. With
//                        this group the base features are the first (left) arm's.
//   held                 1 when the gripper is closed on something: it counts as closed
//                        (robot_state_t's gripper_closed) with the fingers more than
//                        kHeldOpeningM apart in all (also, briefly, while it closes);
//                        with "arm1" also arm1_held, the second arm's
//   since_slow           ticks since the last slow call (since the episode's start
//                        before one) / 100, at most 1
//   slow_calls           slow calls so far in the episode / 20, at most 1
//   task_0..task_9       (group "task") one-hot task index in its suite. A deviation
//                        from the paper, whose switcher sees the robot state only.
constexpr int kSwitcherStateDim = 28;                  // the base features, every layout's first ones
constexpr int kArmFeatures = 25;                       // per arm: ee_x .. q7 of the base features
const std::vector<std::string>& SwitcherStateNames();  // the base features' names
constexpr double kHeldOpeningM = 0.01;
constexpr int kSinceSlowTicks = 100, kSlowCallsScale = 20, kTaskSlots = 10;

struct StateNormalization {
  Vector offset = Vector::Zero(kSwitcherStateDim);
  Vector scale = Vector::Ones(kSwitcherStateDim);
};
// Of the base layout; the joints' ranges are those of `robot` (robot/arm_model.h:
// panda, rm75; throws std::invalid_argument for another name).
StateNormalization DefaultStateNormalization(const std::string& robot = "panda");
// The robot (robot/arm_model.h) whose joint ranges `normalization` scales the first
// arm's joints by, or "" when they are no robot's default ones.
std::string RobotOfNormalization(const StateNormalization& normalization);
nlohmann::json ToJson(const StateNormalization& normalization);
// Throws std::invalid_argument unless both vectors have `dim` positive-scale entries.
StateNormalization StateNormalizationFromJson(const nlohmann::json& j, int dim = kSwitcherStateDim);

// What a decision knows beyond the robot state: the boundary and the episode so far.
struct SwitcherContext {
  int tick = 0;
  int max_steps = 0;         // 0 when unknown
  int previous_system = -1;  // 0 fast, 1 slow, anything else none
  int ticks_since_slow = 0;  // since the last slow call, or since the episode's start
  int slow_calls = 0;        // slow calls so far in the episode
  int task_index = -1;       // in its suite; < 0 unknown
};

// An episode's slow calls, for the context of its next decision. Only the first
// decision at a tick counts (a decision re-opened at the same tick, e.g. by a respawned
// fuser, is the log's re-send), as the log's transitions count them.
class SwitcherHistory {
 public:
  void Reset() { last_slow_tick_ = last_tick_ = -1, slow_calls_ = 0; }
  SwitcherContext Context(int tick, int max_steps, int previous_system, int task_index) const;
  void Record(int system, int tick);  // the decision just taken at `tick`

 private:
  int last_slow_tick_ = -1;
  int last_tick_ = -1;
  int slow_calls_ = 0;
};

// Which features a switcher sees: the 28 base ones, then the named extra groups
// (arm1, held, since_slow, slow_calls, task) in that order.
class SwitcherStateLayout {
 public:
  SwitcherStateLayout() = default;  // the base features only, of one Panda
  // Throws std::invalid_argument naming an unknown or repeated group, or an unknown robot
  // (whose joint ranges the default normalisation uses).
  explicit SwitcherStateLayout(const std::vector<std::string>& extras, const std::string& robot = "panda");
  // From a model's or a dataset's feature names; throws std::invalid_argument when they
  // are not the base names followed by whole groups in order. The names carry no robot:
  // such a layout's DefaultNormalization() is the Panda's, so use the normalisation
  // stored beside the names (a manifest's, a transitions file's) instead.
  static SwitcherStateLayout FromFeatureNames(const std::vector<std::string>& names);
  static const std::vector<std::string>& Groups();  // every extra group, in order

  int dim() const { return static_cast<int>(names_.size()); }
  int num_arms() const { return has("arm1") ? 2 : 1; }
  const std::string& robot() const { return robot_; }
  const std::vector<std::string>& names() const { return names_; }
  const std::vector<std::string>& extras() const { return extras_; }
  bool has(const std::string& group) const;
  StateNormalization DefaultNormalization() const;
  // `arms`: the arms of the robot state, first one first. Throws std::invalid_argument
  // when there are not num_arms() of them.
  Vector Raw(const std::vector<robot::ArmState>& arms, const SwitcherContext& context) const;
  Vector Normalized(const std::vector<robot::ArmState>& arms, const SwitcherContext& context,
                    const StateNormalization& n) const;
  // One arm's state: a layout of one arm.
  Vector Raw(const robot::ArmState& state, const SwitcherContext& context) const;
  Vector Normalized(const robot::ArmState& state, const SwitcherContext& context, const StateNormalization& n) const;

 private:
  std::vector<std::string> extras_;
  std::vector<std::string> names_ = SwitcherStateNames();
  std::string robot_ = "panda";
};

// previous_system: 0 fast, 1 slow, anything else none.
Vector RawSwitcherState(const robot::ArmState& state, int tick, int max_steps, int previous_system);
Vector NormalizedSwitcherState(const robot::ArmState& state, int tick, int max_steps, int previous_system,
                               const StateNormalization& normalization);

}  // namespace ems::learning::rl
