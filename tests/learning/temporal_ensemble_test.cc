#include "learning/temporal_ensemble.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace ems::learning {
namespace {

// A TCP pose at `position_m` pointing down (half a turn about world x), as at a grasp.
Eigen::Isometry3d DownPose(double x, double y, double z) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x, y, z);
  pose.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return pose;
}

// One 7-D action: motion entries then the gripper command.
std::vector<float> Action(float dx, float dy, float dz, float droll, float dpitch, float dyaw, float gripper) {
  return {dx, dy, dz, droll, dpitch, dyaw, gripper};
}

std::vector<float> Rows(std::initializer_list<std::vector<float>> rows) {
  std::vector<float> out;
  for (const std::vector<float>& row : rows) out.insert(out.end(), row.begin(), row.end());
  return out;
}

void ExpectAction(const std::vector<float>& got, const std::vector<float>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t k = 0; k < want.size(); ++k) EXPECT_NEAR(got[k], want[k], 1e-6) << "entry " << k;
}

TEST(TemporalEnsemble, ALonePredictionIsItsFirstRow) {
  TemporalEnsemble ensemble(0.01);
  const std::vector<float> first = Action(0.3f, -0.2f, -0.5f, 0.1f, 0.0f, -0.2f, -1.0f);
  ExpectAction(ensemble.Add(0, Rows({first, Action(1, 1, 1, 0, 0, 0, 1)}), {DownPose(0.1, 0.0, 0.3)}), first);
  EXPECT_EQ(ensemble.stored(), 1u);
}

// The arm lags a plan: predicted at tick 0, "descend 5 cm, then stop and close"; by tick
// 1 it went down 2 cm, and the new prediction says "the remaining 3 cm". Both target the
// same height, so the ensemble descends 3 cm (-0.6 at 5 cm per unit). Averaging the steps
// (0 and -0.6) would move half as far, and the older plan's "stop" would keep the arm
// hovering above the grasp.
TEST(TemporalEnsemble, AveragesTheTargetsTheRowsLeadToNotTheSteps) {
  TemporalEnsemble ensemble(0.0);  // plain mean
  ensemble.Add(0, Rows({Action(0, 0, -1, 0, 0, 0, -1), Action(0, 0, 0, 0, 0, 0, 1)}), {DownPose(0.1, 0.0, 0.30)});
  const std::vector<float> out =
      ensemble.Add(1, Rows({Action(0, 0, -0.6f, 0, 0, 0, 1), Action(0, 0, 0, 0, 0, 0, 1)}), {DownPose(0.1, 0.0, 0.28)});
  ExpectAction(out, Action(0, 0, -0.6f, 0, 0, 0, 1));
}

TEST(TemporalEnsemble, WeighsTheOldestMostAndClipsTheStep) {
  const double decay = 0.5, w = std::exp(-decay);
  TemporalEnsemble ensemble(decay);
  const Eigen::Isometry3d pose = DownPose(0.0, 0.2, 0.25);
  // Tick 0: +x twice (1 cm per row at 0.2); the arm does not move. Tick 1: the old
  // target is 2 cm off (0.4), the new row 1 cm (0.2); the gripper -1 and +1.
  ensemble.Add(0, Rows({Action(0.2f, 0, 0, 0, 0, 0, -1), Action(0.2f, 0, 0, 0, 0, 0, -1)}), {pose});
  std::vector<float> out = ensemble.Add(1, Rows({Action(0.2f, 0, 0, 0, 0, 0, 1)}), {pose});
  ExpectAction(out, Action(static_cast<float>((0.4 + 0.2 * w) / (1 + w)), 0, 0, 0, 0, 0,
                           static_cast<float>((-1.0 + w) / (1 + w))));
  // A target beyond one step is reached at full speed: 10 cm is 2 units, clipped to 1.
  TemporalEnsemble far(0.0);
  far.Add(0, Rows({Action(1, 0, 0, 0, 0, 0, 0), Action(1, 0, 0, 0, 0, 0, 0)}), {pose});
  ExpectAction(far.Add(1, Rows({Action(1, 0, 0, 0, 0, 0, 0)}), {pose}), Action(1, 0, 0, 0, 0, 0, 0));
}

// Each prediction's gripper command counts as its decision, close (+1) or open (-1): a
// model unsure at the grasp (+0.1, +0.15, +0.05) closes rather than hovering at a mean
// command the arm driver never executes as a close.
TEST(TemporalEnsemble, TheGripperIsTheWeightedVoteOfThePredictionsDecisions) {
  TemporalEnsemble ensemble(0.0);
  const Eigen::Isometry3d pose = DownPose(0.0, 0.0, 0.3);
  const std::vector<float> hold_open = Action(0, 0, 0, 0, 0, 0, -1);
  ensemble.Add(0, Rows({hold_open, Action(0, 0, 0, 0, 0, 0, 0.1f), Action(0, 0, 0, 0, 0, 0, 0.1f)}), {pose});
  ensemble.Add(1, Rows({Action(0, 0, 0, 0, 0, 0, 0.15f), Action(0, 0, 0, 0, 0, 0, 0.1f)}), {pose});
  ExpectAction(ensemble.Add(2, Rows({Action(0, 0, 0, 0, 0, 0, 0.05f)}), {pose}), Action(0, 0, 0, 0, 0, 0, 1));
  // One for open, one for close: a tie, 0 (the arm driver keeps its gripper as it is).
  TemporalEnsemble split(0.0);
  split.Add(0, Rows({hold_open, Action(0, 0, 0, 0, 0, 0, -0.3f)}), {pose});
  ExpectAction(split.Add(1, Rows({Action(0, 0, 0, 0, 0, 0, 0.2f)}), {pose}), Action(0, 0, 0, 0, 0, 0, 0));
}

// Rotations compose as the arm driver applies them (world frame, on the left): two rows
// of 0.1 rad about x then 0.1 rad about z, not executed, are the rotation Rz Rx away.
TEST(TemporalEnsemble, RotationTargetsComposeInTheWorldFrame) {
  TemporalEnsemble ensemble(0.0);
  const Eigen::Isometry3d pose = DownPose(0.0, 0.0, 0.3);
  ensemble.Add(0, Rows({Action(0, 0, 0, 0.2f, 0, 0, -1), Action(0, 0, 0, 0, 0, 0.2f, -1)}), {pose});
  const std::vector<float> out = ensemble.Add(1, Rows({Action(0, 0, 0, 0, 0, 0, -1)}), {pose});
  const Eigen::AngleAxisd both(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                               Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix());
  const Eigen::Vector3d expected = both.axis() * both.angle() / 2.0 / 0.5;  // mean with the new 0, in units of 0.5 rad
  ExpectAction(out, Action(0, 0, 0, static_cast<float>(expected.x()), static_cast<float>(expected.y()),
                           static_cast<float>(expected.z()), -1));
  EXPECT_GT(expected.y(), 1e-3);  // not the sum of the two rows: the composition has a pitch part
}

TEST(TemporalEnsemble, TwoArmsEachFromTheirOwnPose) {
  TemporalEnsemble ensemble(0.0);
  const std::vector<Eigen::Isometry3d> start = {DownPose(0.0, 0.3, 0.3), DownPose(0.0, -0.3, 0.3)};
  // Arm 0 plans +y 5 cm then stays, arm 1 -z 5 cm then stays; by tick 1 arm 0 did it all,
  // arm 1 nothing. The new predictions are holds.
  ensemble.Add(0,
               Rows({Action(0, 1, 0, 0, 0, 0, -1), Action(0, 0, -1, 0, 0, 0, 1),
                     Action(0, 0, 0, 0, 0, 0, -1), Action(0, 0, 0, 0, 0, 0, 1)}),
               start);
  const std::vector<float> hold = Rows({Action(0, 0, 0, 0, 0, 0, -1), Action(0, 0, 0, 0, 0, 0, 1)});
  const std::vector<float> out = ensemble.Add(1, hold, {DownPose(0.0, 0.35, 0.3), DownPose(0.0, -0.3, 0.3)});
  ExpectAction(out, Rows({Action(0, 0, 0, 0, 0, 0, -1), Action(0, 0, -0.5f, 0, 0, 0, 1)}));
}

TEST(TemporalEnsemble, AGapKeepsOnlyWhatStillCoversTheTick) {
  TemporalEnsemble ensemble(0.0);
  const Eigen::Isometry3d pose = DownPose(0.0, 0.0, 0.3);
  ensemble.Add(0, Rows({Action(0, 0, 0, 0, 0, 0, -1), Action(0, 0, 0, 0, 0, 0, -1), Action(0, 0, 0, 0, 0, 0, 1)}),
               {pose});
  // Tick 2 (tick 1 went to the other system): row 2 of tick 0's chunk and the new row 0.
  ExpectAction(ensemble.Add(2, Rows({Action(0.4f, 0, 0, 0, 0, 0, -1)}), {pose}), Action(0.2f, 0, 0, 0, 0, 0, 0));
  // Long after: only the new prediction.
  ExpectAction(ensemble.Add(10, Rows({Action(0.1f, 0, 0, 0, 0, 0, 1)}), {pose}), Action(0.1f, 0, 0, 0, 0, 0, 1));
  EXPECT_EQ(ensemble.stored(), 1u);
  ensemble.Reset();
  EXPECT_EQ(ensemble.stored(), 0u);
}

TEST(TemporalEnsemble, RefusesRowsThatAreNotWholeActionsTicksThatGoBackAndAChangeOfArms) {
  TemporalEnsemble ensemble;
  const Eigen::Isometry3d pose = DownPose(0.0, 0.0, 0.3);
  try {
    ensemble.Add(0, {1.0f, 2.0f, 3.0f}, {pose});
    ADD_FAILURE() << "3 values taken as an action";
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "TemporalEnsemble: 3 values is not a whole number of actions for 1 arm(s)");
  }
  EXPECT_THROW(ensemble.Add(0, Action(0, 0, 0, 0, 0, 0, 0), {}), std::invalid_argument);
  ensemble.Add(5, Action(0, 0, 0, 0, 0, 0, 0), {pose});
  EXPECT_THROW(ensemble.Add(4, Action(0, 0, 0, 0, 0, 0, 0), {pose}), std::invalid_argument);
  EXPECT_THROW(ensemble.Add(6, Rows({Action(0, 0, 0, 0, 0, 0, 0), Action(0, 0, 0, 0, 0, 0, 0)}), {pose, pose}),
               std::invalid_argument);
}

}  // namespace
}  // namespace ems::learning
