#include "learning/rl/switcher_state.h"

#include <stdexcept>

#include "robot/panda_kinematics.h"

namespace ems::learning::rl {

const std::vector<std::string>& SwitcherStateNames() {
  static const std::vector<std::string> names = {
      "ee_x",     "ee_y",     "ee_z",     "rot_c0_x",    "rot_c0_y",     "rot_c0_z",       "rot_c1_x",
      "rot_c1_y", "rot_c1_z", "vel_x",    "vel_y",       "vel_z",        "angvel_x",       "angvel_y",
      "angvel_z", "finger_left", "finger_right", "gripper_closed", "q1", "q2", "q3",
      "q4",       "q5",       "q6",       "q7",          "progress",     "prev_fast",      "prev_slow"};
  return names;
}

StateNormalization DefaultStateNormalization() {
  StateNormalization n;
  // Workspace: table centre at x = y = 0, table top z = 0.8 m, home TCP 0.2 m above it.
  n.offset.segment<3>(0) << 0.0, 0.0, 0.95;
  n.scale.segment<3>(0) << 0.3, 0.3, 0.15;
  // Rotation columns are unit vectors: as they are.
  n.scale.segment<3>(9).setConstant(0.5);   // m/s (a full action is 1 m/s)
  n.scale.segment<3>(12).setConstant(2.0);  // rad/s
  n.offset.segment<2>(15).setConstant(0.02);  // finger slide 0..0.04 m -> -1..1
  n.scale.segment<2>(15).setConstant(0.02);
  n.offset[17] = 0.5;
  n.scale[17] = 0.5;
  const robot::JointVector lower = robot::PandaLowerLimits(), upper = robot::PandaUpperLimits();
  n.offset.segment<7>(18) = 0.5 * (lower + upper);
  n.scale.segment<7>(18) = 0.5 * (upper - lower);
  n.offset[25] = 0.5;  // progress 0..1 -> -1..1
  n.scale[25] = 0.5;
  n.offset.segment<2>(26).setConstant(0.5);
  n.scale.segment<2>(26).setConstant(0.5);
  return n;
}

nlohmann::json ToJson(const StateNormalization& n) {
  return {{"offset", std::vector<double>(n.offset.data(), n.offset.data() + n.offset.size())},
          {"scale", std::vector<double>(n.scale.data(), n.scale.data() + n.scale.size())}};
}

StateNormalization StateNormalizationFromJson(const nlohmann::json& j) {
  const auto offset = j.at("offset").get<std::vector<double>>();
  const auto scale = j.at("scale").get<std::vector<double>>();
  if (offset.size() != kSwitcherStateDim || scale.size() != kSwitcherStateDim) {
    throw std::invalid_argument("state normalisation: expected " + std::to_string(kSwitcherStateDim) +
                                " offsets and scales, got " + std::to_string(offset.size()) + " and " +
                                std::to_string(scale.size()));
  }
  StateNormalization n;
  for (int i = 0; i < kSwitcherStateDim; ++i) {
    if (!(scale[i] > 0)) throw std::invalid_argument("state normalisation: scale of " + SwitcherStateNames()[i] + " is not positive");
    n.offset[i] = offset[i];
    n.scale[i] = scale[i];
  }
  return n;
}

Vector RawSwitcherState(const robot::ArmState& s, int tick, int max_steps, int previous_system) {
  Vector x(kSwitcherStateDim);
  const Eigen::Matrix3d rotation = s.ee_orientation.normalized().toRotationMatrix();
  x.segment<3>(0) = s.ee_position_m;
  x.segment<3>(3) = rotation.col(0);
  x.segment<3>(6) = rotation.col(1);
  x.segment<3>(9) = s.ee_linear_velocity_m_s;
  x.segment<3>(12) = s.ee_angular_velocity_rad_s;
  x[15] = s.finger_left_m;
  x[16] = s.finger_right_m;
  x[17] = s.gripper_closed ? 1.0 : 0.0;
  x.segment<7>(18) = s.joints_rad;
  x[25] = max_steps > 0 ? static_cast<double>(tick) / max_steps : 0.0;
  x[26] = previous_system == 0 ? 1.0 : 0.0;
  x[27] = previous_system == 1 ? 1.0 : 0.0;
  return x;
}

Vector NormalizedSwitcherState(const robot::ArmState& state, int tick, int max_steps, int previous_system,
                               const StateNormalization& n) {
  return (RawSwitcherState(state, tick, max_steps, previous_system) - n.offset).cwiseQuotient(n.scale);
}

}  // namespace ems::learning::rl
