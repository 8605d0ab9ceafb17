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

namespace {

struct Partial {
  EpisodeRecordLog record;
  std::map<int, TickRecord> ticks;
  std::map<int, int> parts;  // bit 1 images, 2 state, 4 command
};

}  // namespace

EpisodeLog ReadEpisodes(const std::string& log_path) { return ReadEpisodes(log_path, ReadEpisodesOptions()); }

EpisodeLog ReadEpisodes(const std::string& log_path, const ReadEpisodesOptions& options) {
  EpisodeLog result;
  std::map<int64_t, Partial> episodes;
  auto wanted = [&](int64_t id) { return options.only_episode_id < 0 || id == options.only_episode_id; };
  auto episode = [&](int64_t id) -> Partial& {
    Partial& partial = episodes[id];
    partial.record.episode_id = id;
    return partial;
  };
  LogDispatcher dispatcher;
  dispatcher.On<task_t>(channels::kTask, [&](const task_t& m, const lcm::LogEvent&) {
    if (!wanted(m.episode_id)) return;
    EpisodeRecordLog& r = episode(m.episode_id).record;
    r.suite = m.suite;
    r.task = m.task_name;
    r.instruction = m.instruction;
    r.seed = m.seed;
    r.max_steps = m.max_steps;
  });
  dispatcher.On<episode_t>(channels::kEpisode, [&](const episode_t& m, const lcm::LogEvent&) {
    if (m.event != episode_t::EVENT_END || !wanted(m.episode_id)) return;
    EpisodeRecordLog& r = episode(m.episode_id).record;
    r.ended = true;
    r.success = m.success;
    r.reason = m.reason;
    r.steps = m.steps;
  });
  dispatcher.On<camera_frame_t>(channels::kCameras, [&](const camera_frame_t& m, const lcm::LogEvent&) {
    if (!wanted(m.episode_id)) return;
    Partial& p = episode(m.episode_id);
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
  });
  dispatcher.On<robot_state_t>(channels::kRobotState, [&](const robot_state_t& m, const lcm::LogEvent&) {
    if (m.num_arms != 1 || m.num_joints != 7) throw std::invalid_argument("bad ROBOT_STATE");
    if (!wanted(m.episode_id)) return;
    Partial& p = episode(m.episode_id);
    TickRecord& t = p.ticks[m.tick];
    t.tick = m.tick;
    for (int i = 0; i < 3; ++i) {
      t.ee_position_m[i] = m.ee_position_m[0][i];
      t.ee_axis_angle_rad[i] = m.ee_axis_angle_rad[0][i];
    }
    t.gripper_fingers_m[0] = m.gripper_fingers_m[0][0];
    t.gripper_fingers_m[1] = m.gripper_fingers_m[0][1];
    for (int i = 0; i < 7; ++i) t.joint_position_rad[i] = m.joint_position_rad[i];
    p.parts[m.tick] |= 2;
  });
  dispatcher.On<arm_command_t>(channels::kArmCommand, [&](const arm_command_t& m, const lcm::LogEvent&) {
    if (m.action_dim != 7) throw std::invalid_argument("bad ARM_COMMAND");
    if (!wanted(m.episode_id)) return;
    Partial& p = episode(m.episode_id);
    if (p.parts[m.tick] & 4) return;  // re-sent after a loss: the first one executed
    TickRecord& t = p.ticks[m.tick];
    t.tick = m.tick;
    std::copy(m.action.begin(), m.action.end(), t.action);
    t.action_source = m.source;
    p.parts[m.tick] |= 4;
  });
  dispatcher.On<sim_state_t>(channels::kSimState, [&](const sim_state_t& m, const lcm::LogEvent&) {
    if (!wanted(m.episode_id)) return;
    Partial& p = episode(m.episode_id);
    TickRecord& t = p.ticks[m.tick];
    if (!t.sim_qpos.empty()) return;  // a re-publish of the same state
    t.tick = m.tick;
    t.sim_qpos = m.qpos;
    t.sim_qvel = m.qvel;
  });
  auto on_chunk = [&](const action_chunk_t& m, const lcm::LogEvent& event) {
    if (!wanted(m.episode_id)) return;
    EpisodeRecordLog& r = episode(m.episode_id).record;
    (event.channel == channels::kActionSlow ? r.source_slow : r.source_fast) = m.model;
  };
  dispatcher.On<action_chunk_t>(channels::kActionSlow, on_chunk);
  dispatcher.On<action_chunk_t>(channels::kActionFast, on_chunk);
  const DispatchReport report = dispatcher.Run(log_path, options.progress);
  result.undecodable = report.TotalUndecodable() + report.TotalRejected();
  result.summary = report.summary;
  for (auto& [id, partial] : episodes) {
    if (id < 0) continue;
    EpisodeRecordLog record = std::move(partial.record);
    const int executed = record.ended ? record.steps : (partial.ticks.empty() ? 0 : partial.ticks.rbegin()->first);
    for (int tick = 0; tick < executed; ++tick) {
      if (partial.parts[tick] == 7) {
        record.ticks.push_back(std::move(partial.ticks[tick]));
      } else {
        record.incomplete_ticks.push_back(tick);
      }
    }
    result.episodes.push_back(std::move(record));
  }
  return result;
}

}  // namespace ems::logger
