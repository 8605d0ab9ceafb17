#pragma once

#include <cstddef>
#include <deque>
#include <vector>

#include <Eigen/Geometry>

#include "robot/osc_pose.h"

namespace ems::learning {

// Temporal ensembling of overlapping chunk predictions (as ACT executes its chunks), for
// this rig's actions: per arm [dx dy dz droll dpitch dyaw gripper], a step from the
// measured TCP pose (robot/osc_pose.h: ActionToTargetPose) and a gripper command.
//
// ACT averages absolute joint targets. Steps cannot be averaged so: an older prediction's
// row for this tick assumes its earlier rows were executed, so when the arm lags a plan
// its "stop" is averaged with newer "still descend" rows. Here each prediction is
// integrated, from the pose it was made at, into the absolute TCP poses its rows lead to;
// the action for a tick is the step from the current pose to the weighted mean of the
// stored targets for that tick (rotation: the mean of their rotation vectors relative to
// the current orientation), entries clipped to [-1, 1]. The gripper is the weighted vote
// of the predictions' decisions (the sign of each command): a mean of commands near +0.1
// stays under the arm driver's close threshold, and the arm waits at the grasp for ever.
// Weights exp(-decay * i), i = 0 the oldest prediction covering the tick. Predictions
// from before a gap in the ticks still count for the ticks they cover; Reset() at every
// episode start. Measured on models/s1_v4 (docs/results.md, "Temporal ensemble").
class TemporalEnsemble {
 public:
  explicit TemporalEnsemble(double decay = 0.01, robot::OscPoseConfig osc = {}) : decay_(decay), osc_(osc) {}

  void Reset() { predictions_.clear(); }
  // Adds `rows` (num_rows x 7 * arms, row r for tick + r) predicted at `tick` from the
  // arms' measured TCP poses `poses` (world frame, one per arm), and returns the
  // ensembled action (7 * arms) for `tick`. Ticks must not decrease within an episode,
  // and every prediction of an episode must have as many arms.
  std::vector<float> Add(int tick, const std::vector<float>& rows, const std::vector<Eigen::Isometry3d>& poses);
  size_t stored() const { return predictions_.size(); }

 private:
  struct Prediction {
    int tick = 0;
    int num_rows = 0;
    std::vector<Eigen::Isometry3d> targets;  // row-major: row r, arm a at r * arms + a
    std::vector<double> grippers;            // the same layout
  };
  double decay_;
  robot::OscPoseConfig osc_;
  std::deque<Prediction> predictions_;  // oldest first
};

}  // namespace ems::learning
