#pragma once

#include <array>

#include <Eigen/Geometry>

namespace ems::robot {

constexpr int kArmDof = 7;
using JointVector = Eigen::Matrix<double, kArmDof, 1>;
using Jacobian6 = Eigen::Matrix<double, 6, kArmDof>;

// One row of Craig's modified Denavit-Hartenberg convention: the frame of joint i is
// RotX(alpha) * TransX(a) * RotZ(q_i) * TransZ(d) relative to frame i-1.
struct DhRow {
  double a_m = 0.0;
  double d_m = 0.0;
  double alpha_rad = 0.0;
};

// The Franka Panda's published kinematics (Franka Control Interface docs).
const std::array<DhRow, kArmDof>& PandaDhTable();
JointVector PandaLowerLimits();
JointVector PandaUpperLimits();
// The home pose robosuite/LIBERO start the Panda from: gripper down, above the table.
JointVector PandaHomePose();

constexpr double kPandaFlangeOffsetM = 0.107;                  // joint 7 frame to flange along z
constexpr double kPandaHandYawRad = -0.785398163397448309616;  // hand mount about z
constexpr double kPandaTcpOffsetM = 0.1034;                    // flange to fingertip centre along z
constexpr double kPandaFingerBaseM = 0.0584;                   // flange to finger joints along z
constexpr double kPandaMaxFingerOpeningM = 0.04;               // per finger

// Forward kinematics and Jacobian of the Panda from the DH table, in the world frame
// given the base pose. The tool centre point (TCP) is between the fingertips, z axis
// along the gripper's approach direction.
class PandaKinematics {
 public:
  explicit PandaKinematics(const Eigen::Isometry3d& base_in_world = Eigen::Isometry3d::Identity());

  const Eigen::Isometry3d& base_in_world() const { return base_in_world_; }

  // Frames of joints 1..7 (index 0..6), then the flange (7) and the TCP (8), in world.
  std::array<Eigen::Isometry3d, kArmDof + 2> Frames(const JointVector& q) const;

  // The TCP pose in world.
  Eigen::Isometry3d TcpPose(const JointVector& q) const;

  // 6x7 geometric Jacobian at the TCP in world coordinates: rows 0-2 linear velocity
  // (m/s per rad/s), rows 3-5 angular velocity.
  Jacobian6 TcpJacobian(const JointVector& q) const;

 private:
  Eigen::Isometry3d base_in_world_;
};

// The TCP offset from joint 7's frame: flange, hand yaw, fingertip offset.
Eigen::Isometry3d PandaJoint7ToTcp();

// One DH row's fixed part RotX(alpha) * TransX(a) * TransZ(d) (the joint rotation about
// z commutes with TransZ(d)); MJCF bodies use it as their pose in the parent.
Eigen::Isometry3d DhFixedTransform(const DhRow& row);

}  // namespace ems::robot
