#pragma once

// LCM channel names of the rig (DESIGN.md §2). One place, on the ground floor beside the
// message types, so every layer (processes, logger, analysis, learning, benchmarks)
// names a channel the same way.
namespace ems::channels {

inline constexpr const char* kSimState = "SIM_STATE";
inline constexpr const char* kArmJoints = "ARM_JOINTS";
inline constexpr const char* kEpisode = "EPISODE";
inline constexpr const char* kEpisodeControl = "EPISODE_CONTROL";
inline constexpr const char* kTask = "TASK";
inline constexpr const char* kCameras = "CAMERAS";
inline constexpr const char* kRobotState = "ROBOT_STATE";
inline constexpr const char* kBoundary = "BOUNDARY";
inline constexpr const char* kSwitchDecision = "SWITCH_DECISION";
inline constexpr const char* kActionSlow = "ACTION_SLOW";
inline constexpr const char* kActionFast = "ACTION_FAST";
// while_waiting continue: the actions the fuser's queue still holds when a decision
// opens (action_chunk_t, its decision_id), for a policy that predicts past them.
inline constexpr const char* kFuserQueue = "FUSER_QUEUE";
inline constexpr const char* kArmCommand = "ARM_COMMAND";
inline constexpr const char* kJointCommand = "JOINT_COMMAND";
inline constexpr const char* kDriverStatus = "DRIVER_STATUS";
inline constexpr const char* kProcessStatus = "PROCESS_STATUS";

}  // namespace ems::channels
