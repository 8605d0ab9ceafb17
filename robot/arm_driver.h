#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Geometry>

#include "robot/osc_pose.h"

namespace ems::robot {

struct ArmDriverConfig {
  OscPoseConfig osc;                     // action scaling and IK
  double action_range_tolerance = 1e-3;  // |a| may exceed 1 by this before it is refused
  // TCP workspace box (world frame, m): targets are clamped into it.
  Eigen::Vector3d workspace_min_m = Eigen::Vector3d(-0.45, -0.5, 0.805);
  Eigen::Vector3d workspace_max_m = Eigen::Vector3d(0.35, 0.5, 1.4);
};

struct ArmDriverCounters {
  int64_t accepted = 0;
  int64_t rejected_non_finite = 0;
  int64_t rejected_out_of_range = 0;
  int64_t clamped_joint_limits = 0;
  int64_t clamped_workspace = 0;
  int64_t watchdog_holds = 0;
};

// The arm driver's logic: validate an action, turn it into joint targets through
// OSC_POSE + IK with the workspace clamp, and count everything it refuses or clamps.
// A refused action yields no command: the caller holds the last targets.
class ArmDriver {
 public:
  struct Result {
    bool accepted = false;
    std::string error;          // why the action was refused
    ArmCommand command;         // valid when accepted
  };

  ArmDriver(const Eigen::Isometry3d& base_in_world, ArmDriverConfig config = {});

  Result Command(const JointVector& q_measured, const ArmAction& action);
  // Joint targets that hold the measured pose (watchdog, refused actions).
  ArmCommand Hold(const JointVector& q_measured, double finger_opening_m);
  void CountWatchdogHold() { ++counters_.watchdog_holds; }

  const ArmDriverCounters& counters() const { return counters_; }

 private:
  OscPoseController controller_;
  ArmDriverConfig config_;
  ArmDriverCounters counters_;
};

}  // namespace ems::robot
