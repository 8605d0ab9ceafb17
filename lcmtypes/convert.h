#pragma once

#include <string>
#include <vector>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_joints_t.hpp"
#include "ems/robot_state_t.hpp"
#include "learning/action_chunk.h"
#include "robot/state_estimator.h"

namespace ems {

// Message <-> library conversions, the one place for them (target lcmtypes_convert: the
// messages' floor joined to robot and learning, for every floor above: processes,
// analysis, the switcher's log reader). The From* functions check sizes and throw
// std::invalid_argument naming the field, so a malformed message is counted, not used.
robot_state_t ToMessage(const robot::ArmState& state, int64_t episode_id, int32_t tick, int64_t utime);
// Several arms in one message (num_arms = arms.size(), joints arm after arm).
robot_state_t ToMessage(const std::vector<robot::ArmState>& arms, int64_t episode_id, int32_t tick, int64_t utime);
// A one-arm state; throws for any other shape (a two-arm state is not read as one arm).
robot::ArmState FromMessage(const robot_state_t& message);
// Arm `arm` of a one- or two-arm state (its slice of the joints); throws on a bad shape.
robot::ArmState ArmOf(const robot_state_t& message, int arm);
std::vector<robot::ArmState> ArmsOf(const robot_state_t& message);  // every arm, in order

action_chunk_t ToMessage(const learning::ActionChunk& chunk, int64_t episode_id, int32_t observation_tick,
                         int64_t decision_id, int8_t source, int64_t inference_us, const std::string& model);
learning::ActionChunk FromMessage(const action_chunk_t& message);

// Why ARM_JOINTS cannot be acted on (not 1 or 2 arms of 7 joints and 2 fingers each, a
// non-finite value), empty if it can.
std::string ArmJointsProblem(const arm_joints_t& message);

}  // namespace ems
