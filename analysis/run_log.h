#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "ems/robot_state_t.hpp"
#include "logger/log_dispatch.h"

namespace ems::analysis {

// The rig's channels (procs/runtime/node/channels.h; a test keeps the two lists equal). Events
// on any other channel are counted as unknown.
const std::vector<std::string>& RigChannels();

// System codes as arm_command_t::SOURCE_* (fast 0, slow 1, fused 2, hold 3).
constexpr int8_t kSourceFast = 0;
constexpr int8_t kSourceSlow = 1;
constexpr int8_t kSourceFused = 2;
constexpr int8_t kSourceHold = 3;
constexpr int8_t kSourceWait = 4;  // idle: a modelled inference is pending

// The executed command of one tick (the first ARM_COMMAND of the tick: re-sends repeat it).
struct CommandRecord {
  int tick = 0;
  int8_t source = kSourceHold;
  int64_t decision_id = 0;
  float gripper = 0;   // action[6]: -1 open, +1 closed
  int64_t log_us = 0;  // logger receive time (wall, microseconds)
};

// One policy inference (the first chunk per decision and system: re-sends repeat it).
struct ChunkRecord {
  int64_t decision_id = 0;
  int8_t source = kSourceFast;  // action_chunk_t::SOURCE_FAST / SOURCE_SLOW
  int observation_tick = 0;
  int num_executable = 0;
  int64_t inference_us = 0;
  int64_t log_us = 0;
};

// A decision boundary (first request; re-requests counted).
struct BoundaryRecord {
  int tick = 0;
  int64_t decision_id = 0;
  int8_t previous_system = -1;
  int requests = 1;    // highest request_count seen
  int64_t log_us = 0;  // receive time of the first request
};

struct DecisionRecord {
  int64_t decision_id = 0;
  int tick = 0;
  int8_t system = 0;  // switch_decision_t::SYSTEM_*
  bool fast_fusion_step = false;
  std::vector<float> q_values;
  std::string algorithm;
};

// The world at the end of one tick (SIM_STATE), for failure classes.
struct SimSnapshot {
  std::vector<double> qpos, qvel;
};

// Everything the log says about one episode, without images.
struct EpisodeTrace {
  int64_t episode_id = -1;
  std::string suite, task, instruction;
  int64_t seed = 0;
  int max_steps = 0;
  int task_index = -1;   // in its suite, from TASK
  bool started = false;  // EPISODE START logged
  bool ended = false;    // EPISODE END logged
  bool success = false;
  std::string reason;  // from EPISODE END
  int steps = 0;       // from EPISODE END
  int64_t start_log_us = -1, end_log_us = -1;
  std::string model_slow, model_fast;
  std::map<int, CommandRecord> commands;        // by tick
  std::vector<ChunkRecord> chunks;              // in log order
  std::vector<BoundaryRecord> boundaries;       // in log order
  std::map<int64_t, DecisionRecord> decisions;  // by decision id (first answer)
  std::map<int, robot_state_t> states;          // ROBOT_STATE by tick (first one)
  std::map<int, SimSnapshot> sim_states;        // SIM_STATE by tick (first one)
};

struct RunLog {
  std::vector<EpisodeTrace> episodes;  // by episode id (ids >= 1)
  logger::DispatchReport read;         // where reading stopped, what was skipped
};

// Reads a run's log once (images are not decoded). Truncated or corrupted logs yield
// what was complete; `read.summary` says where reading stopped.
RunLog ReadRunLog(const std::string& log_path, const logger::LogDispatcher::Progress& progress = {});

}  // namespace ems::analysis
