#include "lcmtypes/convert.h"

#include <cmath>
#include <stdexcept>

#include "ems/arm_command_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "learning/action_fuser.h"
#include "learning/switcher.h"

namespace ems {

// The library's system and source codes are the messages' constants: one meaning on the
// wire and in code.
static_assert(learning::kSystemFast == switch_decision_t::SYSTEM_FAST &&
              learning::kSystemSlow == switch_decision_t::SYSTEM_SLOW);
static_assert(learning::kSystemFast == action_chunk_t::SOURCE_FAST &&
              learning::kSystemSlow == action_chunk_t::SOURCE_SLOW);
static_assert(learning::kSystemFast == arm_command_t::SOURCE_FAST &&
              learning::kSystemSlow == arm_command_t::SOURCE_SLOW &&
              learning::kSourceFused == arm_command_t::SOURCE_FUSED);

robot_state_t ToMessage(const std::vector<robot::ArmState>& arms, int64_t episode_id, int32_t tick, int64_t utime) {
  robot_state_t m{};
  m.utime = utime;
  m.episode_id = episode_id;
  m.tick = tick;
  m.num_arms = static_cast<int32_t>(arms.size());
  for (const robot::ArmState& s : arms) {
    m.ee_position_m.push_back({s.ee_position_m.x(), s.ee_position_m.y(), s.ee_position_m.z()});
    m.ee_quaternion_wxyz.push_back(
        {s.ee_orientation.w(), s.ee_orientation.x(), s.ee_orientation.y(), s.ee_orientation.z()});
    m.ee_axis_angle_rad.push_back({s.ee_axis_angle_rad.x(), s.ee_axis_angle_rad.y(), s.ee_axis_angle_rad.z()});
    m.ee_linear_velocity_m_s.push_back(
        {s.ee_linear_velocity_m_s.x(), s.ee_linear_velocity_m_s.y(), s.ee_linear_velocity_m_s.z()});
    m.ee_angular_velocity_rad_s.push_back(
        {s.ee_angular_velocity_rad_s.x(), s.ee_angular_velocity_rad_s.y(), s.ee_angular_velocity_rad_s.z()});
    m.gripper_fingers_m.push_back({s.finger_left_m, s.finger_right_m});
    m.gripper_closed.push_back(s.gripper_closed);
    m.joint_position_rad.insert(m.joint_position_rad.end(), s.joints_rad.data(), s.joints_rad.data() + robot::kArmDof);
    m.joint_velocity_rad_s.insert(m.joint_velocity_rad_s.end(), s.joint_velocities_rad_s.data(),
                                  s.joint_velocities_rad_s.data() + robot::kArmDof);
  }
  m.num_joints = robot::kArmDof * m.num_arms;
  return m;
}

robot_state_t ToMessage(const robot::ArmState& s, int64_t episode_id, int32_t tick, int64_t utime) {
  return ToMessage(std::vector<robot::ArmState>{s}, episode_id, tick, utime);
}

robot::ArmState ArmOf(const robot_state_t& m, int arm) {
  if (m.num_arms < 1 || m.num_arms > 2 || m.num_joints != robot::kArmDof * m.num_arms || arm < 0 || arm >= m.num_arms) {
    throw std::invalid_argument("robot_state_t: expected 1 or 2 arms of 7 joints (arm " + std::to_string(arm) +
                                "), got " + std::to_string(m.num_arms) + " and " + std::to_string(m.num_joints));
  }
  robot::ArmState s;
  const auto& p = m.ee_position_m[arm];
  const auto& q = m.ee_quaternion_wxyz[arm];
  const auto& aa = m.ee_axis_angle_rad[arm];
  const auto& v = m.ee_linear_velocity_m_s[arm];
  const auto& w = m.ee_angular_velocity_rad_s[arm];
  s.ee_position_m = Eigen::Vector3d(p[0], p[1], p[2]);
  s.ee_orientation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
  s.ee_axis_angle_rad = Eigen::Vector3d(aa[0], aa[1], aa[2]);
  s.ee_linear_velocity_m_s = Eigen::Vector3d(v[0], v[1], v[2]);
  s.ee_angular_velocity_rad_s = Eigen::Vector3d(w[0], w[1], w[2]);
  s.finger_left_m = m.gripper_fingers_m[arm][0];
  s.finger_right_m = m.gripper_fingers_m[arm][1];
  s.gripper_closed = m.gripper_closed[arm];
  for (int i = 0; i < robot::kArmDof; ++i) {
    s.joints_rad[i] = m.joint_position_rad[robot::kArmDof * arm + i];
    s.joint_velocities_rad_s[i] = m.joint_velocity_rad_s[robot::kArmDof * arm + i];
  }
  return s;
}

std::vector<robot::ArmState> ArmsOf(const robot_state_t& m) {
  std::vector<robot::ArmState> arms = {ArmOf(m, 0)};
  for (int arm = 1; arm < m.num_arms; ++arm) arms.push_back(ArmOf(m, arm));
  return arms;
}

robot::ArmState FromMessage(const robot_state_t& m) {
  if (m.num_arms != 1 || m.num_joints != robot::kArmDof) {
    throw std::invalid_argument("robot_state_t: expected 1 arm and 7 joints, got " + std::to_string(m.num_arms) +
                                " and " + std::to_string(m.num_joints));
  }
  return ArmOf(m, 0);
}

action_chunk_t ToMessage(const learning::ActionChunk& chunk, int64_t episode_id, int32_t observation_tick,
                         int64_t decision_id, int8_t source, int64_t inference_us, const std::string& model) {
  action_chunk_t m{};
  m.utime = 0;  // set by the publisher
  m.episode_id = episode_id;
  m.observation_tick = observation_tick;
  m.decision_id = decision_id;
  m.source = source;
  m.num_actions = chunk.num_actions();
  m.action_dim = chunk.action_dim;
  m.actions.resize(m.num_actions);
  for (int i = 0; i < m.num_actions; ++i) m.actions[i].assign(chunk.Row(i), chunk.Row(i) + chunk.action_dim);
  m.num_executable = chunk.num_executable;
  m.inference_us = inference_us;
  m.model = model;
  return m;
}

learning::ActionChunk FromMessage(const action_chunk_t& m) {
  learning::ActionChunk chunk;
  chunk.action_dim = m.action_dim;
  chunk.num_executable = m.num_executable;
  for (const auto& row : m.actions) {
    if (static_cast<int>(row.size()) != m.action_dim) throw std::invalid_argument("action_chunk_t: ragged actions");
    chunk.values.insert(chunk.values.end(), row.begin(), row.end());
  }
  return chunk;
}

std::string ArmJointsProblem(const arm_joints_t& m) {
  if (m.num_arms < 1 || m.num_arms > 2 || m.num_joints != robot::kArmDof * m.num_arms ||
      m.num_fingers != 2 * m.num_arms) {
    return "expected 1 or 2 arms of 7 joints and 2 fingers each";
  }
  for (const std::vector<double>* values : {&m.position_rad, &m.velocity_rad_s, &m.finger_position_m}) {
    for (double value : *values) {
      if (!std::isfinite(value)) return "a joint or finger value is not finite";
    }
  }
  return "";
}

}  // namespace ems
