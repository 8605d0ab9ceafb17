#pragma once

#include <string>

#include <Eigen/Geometry>

namespace ems::robot {

// MJCF fragments of one Panda arm with its parallel gripper, built from primitives and
// the DH table. Names are prefixed with `prefix` ("" for a single arm):
//   joints  <prefix>joint1..7, <prefix>finger_left, <prefix>finger_right
//   site    <prefix>tcp (between the fingertips, z along the approach direction)
//   camera  <prefix>eye_in_hand (on the hand, looking along the approach direction)
//   actuators <prefix>torque1..7 (motors; the world's joint servo drives them),
//             <prefix>gripper (position servo on the left finger; the right follows)
struct ArmMjcf {
  std::string body;       // goes in <worldbody>
  std::string actuators;  // goes in <actuator>
  std::string equality;   // goes in <equality>
};

ArmMjcf PandaArmMjcf(const std::string& prefix, const Eigen::Isometry3d& base_in_world);

// Torque limits of the Panda's joints (N m), as published by Franka.
double PandaTorqueLimit(int joint_index);

}  // namespace ems::robot
