#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "logger/lcm_log_reader.h"
#include "logger/log_dispatch.h"

namespace ems::logger {

// One more arm's part of a tick, for robots of several arms (the tick's own fields are
// the first arm's): its state and the 7 action entries it executed.
struct ArmTick {
  double ee_position_m[3] = {0, 0, 0};
  double ee_axis_angle_rad[3] = {0, 0, 0};
  double gripper_fingers_m[2] = {0, 0};
  double joint_position_rad[7] = {0, 0, 0, 0, 0, 0, 0};
  float action[7] = {0, 0, 0, 0, 0, 0, 0};
};

// One executed tick of an episode as the log has it: the images and robot state the
// policies saw, and the action the arm executed. For two arms the fields are the first
// (left) arm's and further_arms holds the right one.
struct TickRecord {
  int tick = 0;
  std::vector<std::string> view_names;
  std::vector<std::vector<uint8_t>> views_rgb;  // one H x W x 3 buffer per view, rows top-down
  int image_width = 0;
  int image_height = 0;
  double ee_position_m[3] = {0, 0, 0};
  double ee_axis_angle_rad[3] = {0, 0, 0};
  double gripper_fingers_m[2] = {0, 0};
  double joint_position_rad[7] = {0, 0, 0, 0, 0, 0, 0};
  float action[7] = {0, 0, 0, 0, 0, 0, 0};
  int8_t action_source = 0;  // arm_command_t::SOURCE_*
  // The whole world at this tick (SIM_STATE), for teachers that plan on privileged state;
  // empty when the log has none (not needed for a tick to be complete).
  std::vector<double> sim_qpos, sim_qvel;
  std::vector<ArmTick> further_arms;  // arms 1.. (empty for one arm)
  int num_arms() const { return 1 + static_cast<int>(further_arms.size()); }
  // An executed command of 7 entries per arm, the first arm's first: into `action` and
  // further_arms (grown to the command's arms when it has fewer).
  void SetActions(const std::vector<float>& command);
};

// A per-tick series the dataset stores beside the logged observations, as obs/<name>
// (T x cols): privileged quantities derived from SIM_STATE for training targets only
// (a policy never sees them at run time).
struct ObsSeries {
  std::string name;
  int cols = 0;
  std::vector<double> values;  // T x cols, row-major
};

struct EpisodeRecordLog {
  int64_t episode_id = -1;
  std::string suite, task, instruction, reason;
  int64_t seed = 0;
  bool ended = false;  // EPISODE END is in the log
  bool success = false;
  int steps = 0;                         // from EPISODE END
  int max_steps = 0;                     // from TASK
  std::string source_slow, source_fast;  // model descriptions from the action chunks
  std::vector<TickRecord> ticks;         // ticks 0..steps-1 with all parts, in order
  std::vector<int> incomplete_ticks;     // executed ticks missing an image, state or command
};

// Why an assembled episode cannot become a demo, "" when it can: no END (the run was
// cut), no executed tick, no TASK message (lost: no task to label or replay it with),
// executed ticks that miss an image, state or command, or (in a log with SIM_STATE) ticks
// that miss theirs. The reason names the episode's task when it has one.
std::string WhyNotConvertible(const EpisodeRecordLog& episode);

struct EpisodeLog {
  std::vector<EpisodeRecordLog> episodes;  // in episode order
  LcmLogReader::Summary summary;           // where reading stopped, events per channel
  int64_t undecodable = 0;                 // events on known channels that did not decode
};

struct ReadEpisodesOptions {
  int64_t only_episode_id = -1;      // >= 0: assemble (and decode images of) this episode only
  LogDispatcher::Progress progress;  // called after every event (may be empty)
};

// Reads a run's log and assembles its episodes. JPEG views are decoded to RGB. A log
// that ends early yields what is complete (summary.complete is false).
EpisodeLog ReadEpisodes(const std::string& log_path);
EpisodeLog ReadEpisodes(const std::string& log_path, const ReadEpisodesOptions& options);

}  // namespace ems::logger
