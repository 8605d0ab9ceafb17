#include "analysis/rerender.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "ems/arm_command_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/task_t.hpp"
#include "lcmtypes/channels.h"
#include "sim/task.h"
#include "sim/world.h"

namespace ems::analysis {

logger::EpisodeRecordLog RerenderEpisode(const std::string& log_path, int64_t episode_id,
                                         const sim::RenderConfig& config,
                                         const logger::LogDispatcher::Progress& progress) {
  logger::EpisodeRecordLog episode;
  episode.episode_id = episode_id;
  std::map<int, std::vector<double>> qpos_by_tick;
  std::map<int, arm_command_t> commands;
  bool known = false;
  logger::LogDispatcher dispatcher;
  dispatcher.On<task_t>(channels::kTask, [&](const task_t& m, const lcm::LogEvent&) {
    if (m.episode_id != episode_id) return;
    known = true;
    episode.suite = m.suite;
    episode.task = m.task_name;
    episode.instruction = m.instruction;
    episode.seed = m.seed;
  });
  dispatcher.On<episode_t>(channels::kEpisode, [&](const episode_t& m, const lcm::LogEvent&) {
    if (m.episode_id != episode_id || m.event != episode_t::EVENT_END || episode.ended) return;
    episode.ended = true;
    episode.success = m.success;
    episode.reason = m.reason;
    episode.steps = m.steps;
  });
  dispatcher.On<sim_state_t>(channels::kSimState, [&](const sim_state_t& m, const lcm::LogEvent&) {
    if (m.episode_id == episode_id) qpos_by_tick.emplace(m.tick, m.qpos);  // the first one of a tick
  });
  dispatcher.On<arm_command_t>(channels::kArmCommand, [&](const arm_command_t& m, const lcm::LogEvent&) {
    if (m.episode_id == episode_id && m.action_dim >= 7 && m.action_dim % 7 == 0) commands.emplace(m.tick, m);
  });
  dispatcher.Run(log_path, progress);
  if (!known) throw std::invalid_argument("no episode " + std::to_string(episode_id) + " (TASK) in " + log_path);
  if (qpos_by_tick.empty()) {
    throw std::invalid_argument("episode " + std::to_string(episode_id) + " has no SIM_STATE in " + log_path);
  }
  const sim::TaskSpec& task = sim::FindTask(episode.task);
  const sim::World world(task);
  // A two-arm scene has no single wrist camera: unless told others, its own cameras.
  sim::RenderConfig render = config;
  if (task.num_arms > 1 && render.cameras == sim::RenderConfig().cameras) render.cameras = sim::TaskCameras(task);
  sim::OffscreenRenderer renderer(world.model(), render);
  const int executed = episode.ended ? episode.steps : (commands.empty() ? 0 : commands.rbegin()->first + 1);
  for (int tick = 0; tick < executed; ++tick) {
    const auto state = qpos_by_tick.find(tick);
    const auto command = commands.find(tick);
    if (state == qpos_by_tick.end() || command == commands.end()) {
      episode.incomplete_ticks.push_back(tick);
      continue;
    }
    if (static_cast<int>(state->second.size()) != world.model().nq) {
      throw std::invalid_argument("SIM_STATE of tick " + std::to_string(tick) + " has " +
                                  std::to_string(state->second.size()) + " qpos values; task '" + episode.task +
                                  "' has nq = " + std::to_string(world.model().nq));
    }
    logger::TickRecord record;
    record.tick = tick;
    record.view_names = render.cameras;
    for (sim::RgbImage& view : renderer.Render(state->second)) {
      record.image_width = view.width;
      record.image_height = view.height;
      record.views_rgb.push_back(std::move(view.pixels));
    }
    const std::vector<float>& action = command->second.action;
    if (static_cast<int>(action.size()) != 7 * task.num_arms) {
      episode.incomplete_ticks.push_back(tick);  // a command for other arms than the task's
      continue;
    }
    record.SetActions(action);
    record.action_source = command->second.source;
    episode.ticks.push_back(std::move(record));
  }
  return episode;
}

}  // namespace ems::analysis
