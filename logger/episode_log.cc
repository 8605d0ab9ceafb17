#include "logger/episode_log.h"

#include <algorithm>
#include <stdexcept>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/camera_frame_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/task_t.hpp"
#include "lcmtypes/channels.h"
#include "lcmtypes/image_codec.h"

namespace ems::logger {

void TickRecord::SetActions(const std::vector<float>& command) {
  const int arms = static_cast<int>(command.size()) / 7;
  if (num_arms() < arms) further_arms.resize(arms - 1);
  for (int arm = 0; arm < arms; ++arm) {
    float* own = arm == 0 ? action : further_arms[arm - 1].action;
    std::copy(command.begin() + 7 * arm, command.begin() + 7 * (arm + 1), own);
  }
}

namespace {

struct Partial {
  EpisodeRecordLog record;
  std::map<int, TickRecord> ticks;
  std::map<int, int> parts;         // bit 1 images, 2 state, 4 command
  int num_arms = 0;                 // of the first ROBOT_STATE
  std::map<int, int> command_arms;  // arms of each tick's command
};

constexpr int kMaxArms = 2;

// Every wanted episode's ticks as the log's events arrive, one handler per channel; a
// tick is complete once it has its images, its state and its command. Copies of a tick's
// message (a re-render, a re-publish, a re-sent command) count once.
class EpisodeCollector {
 public:
  explicit EpisodeCollector(int64_t only_episode_id) : only_(only_episode_id) {}

  void OnTask(const task_t& m) {
    if (!Wanted(m.episode_id)) return;
    EpisodeRecordLog& r = Of(m.episode_id).record;
    r.suite = m.suite;
    r.task = m.task_name;
    r.instruction = m.instruction;
    r.seed = m.seed;
    r.max_steps = m.max_steps;
  }

  void OnEpisode(const episode_t& m) {
    if (m.event != episode_t::EVENT_END || !Wanted(m.episode_id)) return;
    EpisodeRecordLog& r = Of(m.episode_id).record;
    r.ended = true;
    r.success = m.success;
    r.reason = m.reason;
    r.steps = m.steps;
  }

  void OnCameras(const camera_frame_t& m) {
    if (!Wanted(m.episode_id)) return;
    Partial& p = Of(m.episode_id);
    if (p.parts[m.tick] & 1) return;  // re-rendered after a wait
    TickRecord& t = p.ticks[m.tick];
    t.tick = m.tick;
    t.view_names = m.view_names;
    for (const image_t& image : m.images) {
      t.views_rgb.push_back(lcmtypes::DecodeImage(image));
      t.image_width = image.width;
      t.image_height = image.height;
    }
    p.parts[m.tick] |= 1;
  }

  // The arm count of an episode is its first ROBOT_STATE's; a message of another count
  // is the log's fault, as is a command of another width.
  void OnState(const robot_state_t& m) {
    if (m.num_arms < 1 || m.num_arms > kMaxArms || m.num_joints != 7 * m.num_arms) {
      throw std::invalid_argument("bad ROBOT_STATE");
    }
    if (!Wanted(m.episode_id)) return;
    Partial& p = Of(m.episode_id);
    if (p.num_arms == 0) p.num_arms = m.num_arms;
    if (m.num_arms != p.num_arms) throw std::invalid_argument("bad ROBOT_STATE: the arm count changed");
    TickRecord& t = p.ticks[m.tick];
    t.tick = m.tick;
    t.further_arms.resize(m.num_arms - 1);
    for (int arm = 0; arm < m.num_arms; ++arm) {
      double* position = arm == 0 ? t.ee_position_m : t.further_arms[arm - 1].ee_position_m;
      double* axis_angle = arm == 0 ? t.ee_axis_angle_rad : t.further_arms[arm - 1].ee_axis_angle_rad;
      double* fingers = arm == 0 ? t.gripper_fingers_m : t.further_arms[arm - 1].gripper_fingers_m;
      double* joints = arm == 0 ? t.joint_position_rad : t.further_arms[arm - 1].joint_position_rad;
      for (int i = 0; i < 3; ++i) {
        position[i] = m.ee_position_m[arm][i];
        axis_angle[i] = m.ee_axis_angle_rad[arm][i];
      }
      fingers[0] = m.gripper_fingers_m[arm][0];
      fingers[1] = m.gripper_fingers_m[arm][1];
      for (int i = 0; i < 7; ++i) joints[i] = m.joint_position_rad[7 * arm + i];
    }
    p.parts[m.tick] |= 2;
  }

  void OnCommand(const arm_command_t& m) {
    if (m.action_dim < 7 || m.action_dim > 7 * kMaxArms || m.action_dim % 7 != 0) {
      throw std::invalid_argument("bad ARM_COMMAND");
    }
    if (!Wanted(m.episode_id)) return;
    Partial& p = Of(m.episode_id);
    if (p.parts[m.tick] & 4) return;  // re-sent after a loss: the first one executed
    TickRecord& t = p.ticks[m.tick];
    t.tick = m.tick;
    t.SetActions(m.action);
    t.action_source = m.source;
    p.parts[m.tick] |= 4;
    p.command_arms[m.tick] = m.action_dim / 7;
  }

  void OnSimState(const sim_state_t& m) {
    if (!Wanted(m.episode_id)) return;
    Partial& p = Of(m.episode_id);
    TickRecord& t = p.ticks[m.tick];
    if (!t.sim_qpos.empty()) return;  // a re-publish of the same state
    t.tick = m.tick;
    t.sim_qpos = m.qpos;
    t.sim_qvel = m.qvel;
  }

  void OnChunk(const action_chunk_t& m, bool slow) {
    if (!Wanted(m.episode_id)) return;
    EpisodeRecordLog& r = Of(m.episode_id).record;
    (slow ? r.source_slow : r.source_fast) = m.model;
  }

  // Each episode with its complete ticks up to its last executed one, and the others
  // listed as incomplete.
  std::vector<EpisodeRecordLog> TakeEpisodes() {
    std::vector<EpisodeRecordLog> records;
    for (auto& [id, partial] : episodes_) {
      if (id < 0) continue;
      EpisodeRecordLog record = std::move(partial.record);
      const int executed = record.ended ? record.steps : (partial.ticks.empty() ? 0 : partial.ticks.rbegin()->first);
      for (int tick = 0; tick < executed; ++tick) {
        // A command for another arm count than the state's makes the tick incomplete.
        const auto arms = partial.command_arms.find(tick);
        if (partial.parts[tick] == 7 && arms != partial.command_arms.end() && arms->second == partial.num_arms) {
          record.ticks.push_back(std::move(partial.ticks[tick]));
        } else {
          record.incomplete_ticks.push_back(tick);
        }
      }
      records.push_back(std::move(record));
    }
    return records;
  }

 private:
  bool Wanted(int64_t id) const { return only_ < 0 || id == only_; }
  Partial& Of(int64_t id) {
    Partial& partial = episodes_[id];
    partial.record.episode_id = id;
    return partial;
  }

  int64_t only_;
  std::map<int64_t, Partial> episodes_;
};

}  // namespace

std::string WhyNotConvertible(const EpisodeRecordLog& e) {
  const std::string task = e.task.empty() ? "" : "(" + e.task + ") ";
  if (!e.ended) return task + "has no END: " + std::to_string(e.ticks.size()) + " complete ticks not converted";
  if (e.ticks.empty()) return task + "has no executed tick: skipped";
  if (e.task.empty()) return "has no TASK message: skipped";
  if (!e.incomplete_ticks.empty()) {
    return "misses parts of " + std::to_string(e.incomplete_ticks.size()) + " ticks (first " +
           std::to_string(e.incomplete_ticks.front()) + "): skipped";
  }
  // A log with SIM_STATE has it at every tick: one lost leaves the tick without its
  // privileged labels (and a replay without its state).
  int with_state = 0, first_without = -1;
  for (const TickRecord& t : e.ticks) {
    if (!t.sim_qpos.empty()) {
      ++with_state;
    } else if (first_without < 0) {
      first_without = t.tick;
    }
  }
  if (with_state > 0 && first_without >= 0) {
    return "misses the SIM_STATE of " + std::to_string(e.ticks.size() - with_state) + " ticks (first " +
           std::to_string(first_without) + "): skipped";
  }
  return "";
}

EpisodeLog ReadEpisodes(const std::string& log_path) { return ReadEpisodes(log_path, ReadEpisodesOptions()); }

EpisodeLog ReadEpisodes(const std::string& log_path, const ReadEpisodesOptions& options) {
  EpisodeCollector episodes(options.only_episode_id);
  LogDispatcher dispatcher;
  using Event = lcm::LogEvent;
  dispatcher.On<task_t>(channels::kTask, [&](const task_t& m, const Event&) { episodes.OnTask(m); });
  dispatcher.On<episode_t>(channels::kEpisode, [&](const episode_t& m, const Event&) { episodes.OnEpisode(m); });
  dispatcher.On<camera_frame_t>(channels::kCameras,
                                [&](const camera_frame_t& m, const Event&) { episodes.OnCameras(m); });
  dispatcher.On<robot_state_t>(channels::kRobotState,
                               [&](const robot_state_t& m, const Event&) { episodes.OnState(m); });
  dispatcher.On<arm_command_t>(channels::kArmCommand,
                               [&](const arm_command_t& m, const Event&) { episodes.OnCommand(m); });
  dispatcher.On<sim_state_t>(channels::kSimState, [&](const sim_state_t& m, const Event&) { episodes.OnSimState(m); });
  const auto on_chunk = [&](const action_chunk_t& m, const Event& event) {
    episodes.OnChunk(m, event.channel == channels::kActionSlow);
  };
  dispatcher.On<action_chunk_t>(channels::kActionSlow, on_chunk);
  dispatcher.On<action_chunk_t>(channels::kActionFast, on_chunk);
  const DispatchReport report = dispatcher.Run(log_path, options.progress);
  EpisodeLog result;
  result.undecodable = report.TotalUndecodable() + report.TotalRejected();
  result.summary = report.summary;
  result.episodes = episodes.TakeEpisodes();
  return result;
}

}  // namespace ems::logger
