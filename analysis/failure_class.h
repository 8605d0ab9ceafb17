#pragma once

#include <map>
#include <string>
#include <vector>

#include "analysis/run_log.h"

namespace ems::analysis {

// Why a failed episode failed, from its logged world state and contacts. The classes,
// for the first goal that does not hold at the end:
//   never_grasped            no object was ever held;
//   wrong_object             another object was held, the goal's object never;
//   dropped_in_transport     the goal's object was held and lost with the gripper closed;
//   released_off_target      the gripper opened on it away from where it belongs;
//   still_trying_at_timeout  it is held when the time runs out;
//   fault                    the episode ended by a fault (stall, hold), not a timeout.
// A success is "success"; an episode whose log has no SIM_STATE is "unknown".
// An object is held at a tick when a finger touches it and it is lifted at least 1 cm
// above where it stood at the episode's first logged state.
const std::vector<std::string>& FailureClasses();

// What one tick shows about the goal in question.
struct TickEvidence {
  int tick = 0;
  bool goal_object_held = false;
  bool other_object_held = false;
  bool gripper_closed = false;  // the command executed at this tick (ARM_COMMAND gripper > 0)
};

// The class from the per-tick evidence (ticks in order). `reason` is the episode's end
// reason (success, timeout, fault, ...).
std::string FailureClassOf(const std::vector<TickEvidence>& ticks, bool success, const std::string& reason);

// The evidence of an episode's logged SIM_STATE for its first goal that does not hold
// at the last state (the last goal when all hold), replayed into the task's world.
// Throws std::invalid_argument for an unknown task or states that do not fit it.
std::vector<TickEvidence> EvidenceOfEpisode(const EpisodeTrace& trace);

// FailureClassOf(EvidenceOfEpisode(trace), ...) with "unknown" when nothing was logged.
std::string ClassifyEpisode(const EpisodeTrace& trace, bool success, const std::string& reason);

}  // namespace ems::analysis
