#include "robot/panda_kinematics.h"

#include <random>

#include <gtest/gtest.h>

#include "sim/world.h"

namespace ems::robot {
namespace {

JointVector RandomConfiguration(std::mt19937_64& rng) {
  const JointVector lower = PandaLowerLimits(), upper = PandaUpperLimits();
  JointVector q;
  for (int i = 0; i < kArmDof; ++i) q[i] = std::uniform_real_distribution<double>(lower[i], upper[i])(rng);
  return q;
}

// The Eigen FK of the DH table must agree with MuJoCo's pose of the `tcp` site in the
// MJCF generated from the same table.
TEST(PandaKinematics, MatchesMujocoTcpSiteOverRandomConfigurations) {
  sim::TaskSpec empty;
  empty.name = "free_space";
  sim::World world(empty);
  const mjModel& m = world.model();
  mjData* d = const_cast<mjData*>(&world.data());
  const int site = sim::RequireId(m, mjOBJ_SITE, "tcp");
  const PandaKinematics kinematics(sim::RobotBaseInWorld());
  std::mt19937_64 rng(7);
  double worst_position_m = 0, worst_rotation = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const JointVector q = RandomConfiguration(rng);
    for (int i = 0; i < kArmDof; ++i)
      d->qpos[m.jnt_qposadr[sim::RequireId(m, mjOBJ_JOINT, "joint" + std::to_string(i + 1))]] = q[i];
    mj_kinematics(&m, d);
    const Eigen::Isometry3d fk = kinematics.TcpPose(q);
    const Eigen::Vector3d mj_position(d->site_xpos[3 * site], d->site_xpos[3 * site + 1], d->site_xpos[3 * site + 2]);
    const Eigen::Matrix3d mj_rotation =
        Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->site_xmat + 9 * site);
    worst_position_m = std::max(worst_position_m, (fk.translation() - mj_position).norm());
    worst_rotation = std::max(worst_rotation, (fk.linear() - mj_rotation).cwiseAbs().maxCoeff());
  }
  RecordProperty("worst_position_error_m", std::to_string(worst_position_m));
  EXPECT_LT(worst_position_m, 1e-6);
  EXPECT_LT(worst_rotation, 1e-6);
}

TEST(PandaKinematics, JacobianMatchesFiniteDifferences) {
  const PandaKinematics kinematics;
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const JointVector q = RandomConfiguration(rng);
    const Jacobian6 analytic = kinematics.TcpJacobian(q);
    const Eigen::Isometry3d pose = kinematics.TcpPose(q);
    constexpr double kStep = 1e-7;
    for (int i = 0; i < kArmDof; ++i) {
      JointVector q_plus = q;
      q_plus[i] += kStep;
      const Eigen::Isometry3d moved = kinematics.TcpPose(q_plus);
      const Eigen::Vector3d linear = (moved.translation() - pose.translation()) / kStep;
      const Eigen::AngleAxisd turn(moved.linear() * pose.linear().transpose());
      const Eigen::Vector3d angular = turn.axis() * turn.angle() / kStep;
      EXPECT_LT((linear - analytic.block<3, 1>(0, i)).norm(), 1e-5);
      EXPECT_LT((angular - analytic.block<3, 1>(3, i)).norm(), 1e-5);
    }
  }
}

TEST(PandaKinematics, HomePosePointsTheGripperDown) {
  const PandaKinematics kinematics;
  const Eigen::Isometry3d home = kinematics.TcpPose(PandaHomePose());
  EXPECT_LT(home.linear().col(2).z(), -0.99);
  EXPECT_GT(home.translation().x(), 0.3);
}

}  // namespace
}  // namespace ems::robot
