#pragma once

#include <cstdint>
#include <string>

#include "robot/osc_pose.h"
#include "sim/expert.h"
#include "sim/world.h"

namespace ems::sim {

struct EpisodeOutcome {
  std::string task;
  uint64_t seed = 0;
  bool success = false;
  int steps = 0;  // control ticks until success or timeout
};

// One in-process episode of the expert: reset, then act/IK/step until the task
// succeeds or times out (LIBERO ends an episode at the first successful tick).
EpisodeOutcome RunExpertEpisode(World& world, ExpertPolicy& expert, const robot::OscPoseController& controller,
                                uint64_t seed);

}  // namespace ems::sim
