#include "robot/panda_kinematics.h"

#include <cmath>

namespace ems::robot {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

const std::array<DhRow, kArmDof>& PandaDhTable() {
  static const std::array<DhRow, kArmDof> table = {{
      {0.0, 0.333, 0.0},
      {0.0, 0.0, -kPi / 2},
      {0.0, 0.316, kPi / 2},
      {0.0825, 0.0, kPi / 2},
      {-0.0825, 0.384, -kPi / 2},
      {0.0, 0.0, kPi / 2},
      {0.088, 0.0, kPi / 2},
  }};
  return table;
}

JointVector PandaLowerLimits() {
  return (JointVector() << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973).finished();
}

JointVector PandaUpperLimits() {
  return (JointVector() << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973).finished();
}

JointVector PandaHomePose() {
  return (JointVector() << 0.0, kPi / 16, 0.0, -kPi / 2 - kPi / 3, 0.0, kPi - 0.2, kPi / 4).finished();
}

Eigen::Isometry3d DhFixedTransform(const DhRow& row) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.rotate(Eigen::AngleAxisd(row.alpha_rad, Eigen::Vector3d::UnitX()));
  t.translate(Eigen::Vector3d(row.a_m, 0.0, row.d_m));
  return t;
}

Eigen::Isometry3d PandaJoint7ToTcp() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translate(Eigen::Vector3d(0.0, 0.0, kPandaFlangeOffsetM));
  t.rotate(Eigen::AngleAxisd(kPandaHandYawRad, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0.0, 0.0, kPandaTcpOffsetM));
  return t;
}

PandaKinematics::PandaKinematics(const Eigen::Isometry3d& base_in_world) : base_in_world_(base_in_world) {}

std::array<Eigen::Isometry3d, kArmDof + 2> PandaKinematics::Frames(const JointVector& q) const {
  std::array<Eigen::Isometry3d, kArmDof + 2> frames;
  Eigen::Isometry3d t = base_in_world_;
  const auto& table = PandaDhTable();
  for (int i = 0; i < kArmDof; ++i) {
    t = t * DhFixedTransform(table[i]);
    t.rotate(Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()));
    frames[i] = t;
  }
  frames[kArmDof] = t * Eigen::Translation3d(0.0, 0.0, kPandaFlangeOffsetM);
  frames[kArmDof + 1] = t * PandaJoint7ToTcp();
  return frames;
}

Eigen::Isometry3d PandaKinematics::TcpPose(const JointVector& q) const { return Frames(q)[kArmDof + 1]; }

Jacobian6 PandaKinematics::TcpJacobian(const JointVector& q) const {
  const auto frames = Frames(q);
  const Eigen::Vector3d tcp = frames[kArmDof + 1].translation();
  Jacobian6 jacobian;
  for (int i = 0; i < kArmDof; ++i) {
    const Eigen::Vector3d axis = frames[i].linear().col(2);
    jacobian.block<3, 1>(0, i) = axis.cross(tcp - frames[i].translation());
    jacobian.block<3, 1>(3, i) = axis;
  }
  return jacobian;
}

}  // namespace ems::robot
