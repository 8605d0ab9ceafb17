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
constexpr int kSwitcherStateDim = 28;
const std::vector<std::string>& SwitcherStateNames();

struct StateNormalization {
  Vector offset = Vector::Zero(kSwitcherStateDim);
  Vector scale = Vector::Ones(kSwitcherStateDim);
};
StateNormalization DefaultStateNormalization();
nlohmann::json ToJson(const StateNormalization& normalization);
// Throws std::invalid_argument unless both vectors have kSwitcherStateDim positive-scale entries.
StateNormalization StateNormalizationFromJson(const nlohmann::json& j);

// previous_system: 0 fast, 1 slow, anything else none.
Vector RawSwitcherState(const robot::ArmState& state, int tick, int max_steps, int previous_system);
Vector NormalizedSwitcherState(const robot::ArmState& state, int tick, int max_steps, int previous_system,
                               const StateNormalization& normalization);

}  // namespace ems::learning::rl
