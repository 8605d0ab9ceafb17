#pragma once

#include <vector>

#include "ems/robot_state_t.hpp"

namespace ems::testing {

// A well-formed one-arm ROBOT_STATE: the TCP at `ee_position_m`, identity orientation,
// at rest, fingers open, every joint at `joint_rad`.
inline robot_state_t SampleRobotState(const std::vector<double>& ee_position_m, double joint_rad) {
  robot_state_t state{};
  state.num_arms = 1;
  state.ee_position_m = {ee_position_m};
  state.ee_quaternion_wxyz = {{1, 0, 0, 0}};
  state.ee_axis_angle_rad = {{0, 0, 0}};
  state.ee_linear_velocity_m_s = {{0, 0, 0}};
  state.ee_angular_velocity_rad_s = {{0, 0, 0}};
  state.gripper_fingers_m = {{0.04, 0.04}};
  state.gripper_closed = {false};
  state.num_joints = 7;
  state.joint_position_rad = std::vector<double>(7, joint_rad);
  state.joint_velocity_rad_s = std::vector<double>(7, 0.0);
  return state;
}

}  // namespace ems::testing
