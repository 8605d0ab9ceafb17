#pragma once
// Messages whose numbers must all be finite. A state or an action with a NaN or an
// infinity in it is refused where messages are decoded (LcmNode::Subscribe in every rig
// process, LogDispatcher for every log reader), as an undecodable one is: a handler never
// sees it, so it can neither take a tick's place nor poison a policy's input.
#include <cmath>
#include <vector>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/arm_joints_t.hpp"
#include "ems/joint_command_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/sim_state_t.hpp"

namespace ems::lcmtypes {

template <typename T>
bool AllFinite(const std::vector<T>& values) {
  for (const T& v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

template <typename T>
bool AllFinite(const std::vector<std::vector<T>>& rows) {
  for (const std::vector<T>& row : rows) {
    if (!AllFinite(row)) return false;
  }
  return true;
}

// Types without numbers to check.
template <typename Message>
bool MessageFinite(const Message&) {
  return true;
}

inline bool MessageFinite(const robot_state_t& m) {
  return AllFinite(m.ee_position_m) && AllFinite(m.ee_quaternion_wxyz) && AllFinite(m.ee_axis_angle_rad) &&
         AllFinite(m.ee_linear_velocity_m_s) && AllFinite(m.ee_angular_velocity_rad_s) &&
         AllFinite(m.gripper_fingers_m) && AllFinite(m.joint_position_rad) && AllFinite(m.joint_velocity_rad_s);
}
inline bool MessageFinite(const sim_state_t& m) { return AllFinite(m.qpos) && AllFinite(m.qvel); }
inline bool MessageFinite(const arm_joints_t& m) {
  return AllFinite(m.position_rad) && AllFinite(m.velocity_rad_s) && AllFinite(m.finger_position_m);
}
inline bool MessageFinite(const joint_command_t& m) {
  return AllFinite(m.joint_target_rad) && AllFinite(m.finger_target_m);
}
inline bool MessageFinite(const arm_command_t& m) { return AllFinite(m.action); }
inline bool MessageFinite(const action_chunk_t& m) { return AllFinite(m.actions); }

// Non-finite actions are counted as refused actions, other non-finite messages as bad ones.
template <typename Message>
constexpr bool kCarriesActions = false;
template <>
inline constexpr bool kCarriesActions<arm_command_t> = true;
template <>
inline constexpr bool kCarriesActions<action_chunk_t> = true;
template <>
inline constexpr bool kCarriesActions<joint_command_t> = true;

}  // namespace ems::lcmtypes
