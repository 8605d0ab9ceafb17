#include "robot/panda_mjcf.h"

#include <sstream>

#include "robot/panda_kinematics.h"

namespace ems::robot {

namespace {

std::string Vec(const Eigen::Vector3d& v) {
  std::ostringstream out;
  out.precision(17);
  out << v.x() << ' ' << v.y() << ' ' << v.z();
  return out.str();
}

std::string Quat(const Eigen::Matrix3d& rotation) {
  const Eigen::Quaterniond q(rotation);
  std::ostringstream out;
  out.precision(17);
  out << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z();
  return out.str();
}

// Link radius by joint index: shoulder links are thicker than the wrist.
constexpr double kLinkRadiusM[kArmDof] = {0.06, 0.06, 0.06, 0.055, 0.055, 0.045, 0.04};
// Link masses close to the Panda's published ones (kg), split between housing and segment.
constexpr double kLinkMassKg[kArmDof] = {2.7, 2.7, 2.0, 2.0, 2.4, 1.3, 0.5};
// Arm geoms collide with the world (objects, table) but not with each other.
constexpr const char* kArmCollision = "contype=\"2\" conaffinity=\"1\"";
constexpr const char* kLinkRgba = "0.92 0.92 0.94 1";
constexpr const char* kJointRgba = "0.25 0.25 0.28 1";

}  // namespace

double PandaTorqueLimit(int joint_index) { return joint_index < 4 ? 87.0 : 12.0; }

ArmMjcf PandaArmMjcf(const std::string& prefix, const Eigen::Isometry3d& base_in_world) {
  const auto& table = PandaDhTable();
  const JointVector lower = PandaLowerLimits();
  const JointVector upper = PandaUpperLimits();
  std::ostringstream body;
  body.precision(17);
  body << "<body name=\"" << prefix << "link0\" pos=\"" << Vec(base_in_world.translation()) << "\" quat=\""
       << Quat(base_in_world.linear()) << "\">\n"
       << "  <geom type=\"cylinder\" size=\"0.07 0.05\" pos=\"0 0 0.05\" rgba=\"" << kJointRgba << "\" "
       << kArmCollision << "/>\n"
       << "  <geom type=\"capsule\" fromto=\"0 0 0.05 0 0 " << table[0].d_m - 0.06 << "\" size=\"" << kLinkRadiusM[0]
       << "\" rgba=\"" << kLinkRgba << "\" " << kArmCollision << "/>\n";
  for (int i = 0; i < kArmDof; ++i) {
    const Eigen::Isometry3d fixed = DhFixedTransform(table[i]);
    body << "<body name=\"" << prefix << "link" << i + 1 << "\" pos=\"" << Vec(fixed.translation()) << "\" quat=\""
         << Quat(fixed.linear()) << "\">\n"
         << "  <joint name=\"" << prefix << "joint" << i + 1 << "\" type=\"hinge\" axis=\"0 0 1\" range=\"" << lower[i]
         << ' ' << upper[i] << "\" damping=\"0.5\" armature=\"0.1\"/>\n"
         << "  <geom type=\"cylinder\" size=\"" << kLinkRadiusM[i] << ' ' << kLinkRadiusM[i] << "\" rgba=\""
         << kJointRgba << "\" mass=\"" << 0.4 * kLinkMassKg[i] << "\" " << kArmCollision << "/>\n";
    // The segment to the next joint's origin (or the flange), expressed in this frame.
    const Eigen::Vector3d next =
        i + 1 < kArmDof ? DhFixedTransform(table[i + 1]).translation() : Eigen::Vector3d(0, 0, kPandaFlangeOffsetM);
    if (next.norm() > 1e-6) {
      body << "  <geom type=\"capsule\" fromto=\"0 0 0 " << Vec(next) << "\" size=\"" << kLinkRadiusM[i] << "\" rgba=\""
           << kLinkRgba << "\" mass=\"" << 0.6 * kLinkMassKg[i] << "\" " << kArmCollision << "/>\n";
    }
  }
  // The hand: flange, yawed mount, palm, two fingers sliding along the hand's y axis.
  Eigen::Isometry3d hand = Eigen::Isometry3d::Identity();
  hand.translate(Eigen::Vector3d(0, 0, kPandaFlangeOffsetM));
  hand.rotate(Eigen::AngleAxisd(kPandaHandYawRad, Eigen::Vector3d::UnitZ()));
  body << "<body name=\"" << prefix << "hand\" pos=\"" << Vec(hand.translation()) << "\" quat=\"" << Quat(hand.linear())
       << "\">\n"
       << "  <geom type=\"box\" size=\"0.025 0.095 0.025\" pos=\"0 0 0.03\" rgba=\"" << kLinkRgba << "\" mass=\"0.7\" "
       << kArmCollision << "/>\n"
       << "  <site name=\"" << prefix << "tcp\" pos=\"0 0 " << kPandaTcpOffsetM
       << "\" size=\"0.005\" rgba=\"1 0 0 0\"/>\n"
       << "  <camera name=\"" << prefix
       << "eye_in_hand\" pos=\"0.06 0 0.0\" quat=\"0 1 0 0\" "
          "fovy=\"75\"/>\n";
  for (const char* side : {"left", "right"}) {
    const double sign = std::string(side) == "left" ? 1.0 : -1.0;
    body << "  <body name=\"" << prefix << "finger_" << side << "\" pos=\"0 0 " << kPandaFingerBaseM << "\">\n"
         << "    <joint name=\"" << prefix << "finger_" << side << "\" type=\"slide\" axis=\"0 " << sign
         << " 0\" range=\"0 " << kPandaMaxFingerOpeningM << "\" damping=\"5\" armature=\"0.01\"/>\n"
         << "    <geom type=\"box\" size=\"0.011 0.007 0.027\" pos=\"0 " << sign * 0.007
         << " 0.028\" friction=\"2 0.05 0.001\" condim=\"4\" rgba=\"" << kJointRgba << "\" " << kArmCollision
         << " mass=\"0.05\"/>\n"
         << "  </body>\n";
  }
  body << "</body>\n";
  for (int i = 0; i < kArmDof; ++i) body << "</body>\n";
  body << "</body>\n";

  std::ostringstream actuators;
  for (int i = 0; i < kArmDof; ++i) {
    actuators << "<motor name=\"" << prefix << "torque" << i + 1 << "\" joint=\"" << prefix << "joint" << i + 1
              << "\" ctrllimited=\"true\" ctrlrange=\"" << -PandaTorqueLimit(i) << ' ' << PandaTorqueLimit(i)
              << "\"/>\n";
  }
  actuators << "<position name=\"" << prefix << "gripper\" joint=\"" << prefix
            << "finger_left\" kp=\"1000\" ctrllimited=\"true\" ctrlrange=\"0 " << kPandaMaxFingerOpeningM
            << "\" forcelimited=\"true\" forcerange=\"-30 30\"/>\n";

  std::ostringstream equality;
  equality << "<joint joint1=\"" << prefix << "finger_right\" joint2=\"" << prefix
           << "finger_left\" polycoef=\"0 1 0 0 0\"/>\n";
  return {body.str(), actuators.str(), equality.str()};
}

}  // namespace ems::robot
