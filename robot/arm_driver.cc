#include "robot/arm_driver.h"

#include <cmath>

namespace ems::robot {

ArmDriver::ArmDriver(const Eigen::Isometry3d& base_in_world, ArmDriverConfig config)
    : controller_(base_in_world, config.osc), config_(config) {}

ArmDriver::Result ArmDriver::Command(const JointVector& q_measured, const ArmAction& action) {
  Result result;
  for (int i = 0; i < kSingleArmActionDim; ++i) {
    if (!std::isfinite(action[i])) {
      ++counters_.rejected_non_finite;
      result.error = "action entry " + std::to_string(i) + " is not finite";
      return result;
    }
    if (std::abs(action[i]) > 1.0 + config_.action_range_tolerance) {
      ++counters_.rejected_out_of_range;
      result.error = "action entry " + std::to_string(i) + " = " + std::to_string(action[i]) + " outside [-1, 1]";
      return result;
    }
  }
  const PandaKinematics& kinematics = controller_.ik().kinematics();
  const Eigen::Isometry3d current = kinematics.TcpPose(q_measured);
  Eigen::Isometry3d target = ActionToTargetPose(current, action, config_.osc);
  const Eigen::Vector3d clamped =
      target.translation().cwiseMax(config_.workspace_min_m).cwiseMin(config_.workspace_max_m);
  if (!clamped.isApprox(target.translation(), 0.0)) ++counters_.clamped_workspace;
  target.translation() = clamped;
  result.command.ik = controller_.ik().Solve(q_measured, target);
  if (result.command.ik.hit_joint_limit) ++counters_.clamped_joint_limits;
  result.command.joints_rad = result.command.ik.q;
  result.command.finger_opening_m = GripperCommandToFingerTarget(action[6]);
  result.accepted = true;
  ++counters_.accepted;
  return result;
}

ArmCommand ArmDriver::Hold(const JointVector& q_measured, double finger_opening_m) {
  ArmCommand command;
  command.joints_rad = q_measured;
  command.finger_opening_m = finger_opening_m;
  command.ik.q = q_measured;
  return command;
}

}  // namespace ems::robot
