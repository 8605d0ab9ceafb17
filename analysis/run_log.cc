#include "analysis/run_log.h"

#include <algorithm>
#include <stdexcept>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/boundary_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "lcmtypes/channels.h"

namespace ems::analysis {

const std::vector<std::string>& RigChannels() {
  static const std::vector<std::string> channels = {
      channels::kSimState,       channels::kArmJoints,    channels::kEpisode,      channels::kEpisodeControl,
      channels::kTask,           channels::kCameras,      channels::kRobotState,   channels::kBoundary,
      channels::kSwitchDecision, channels::kActionSlow,   channels::kActionFast,   channels::kArmCommand,
      channels::kJointCommand,   channels::kDriverStatus, channels::kProcessStatus};
  return channels;
}

namespace {

// The episodes of a log as its events arrive, one handler per channel. Episode ids start
// at 1 (the runner's); 0 and -1 mark messages outside an episode. Copies of a message (a
// re-sent chunk, decision or tick) count once.
class TraceCollector {
 public:
  void OnTask(const task_t& m) {
    EpisodeTrace* e = Of(m.episode_id);
    if (!e) return;
    e->suite = m.suite;
    e->task = m.task_name;
    e->instruction = m.instruction;
    e->seed = m.seed;
    e->max_steps = m.max_steps;
    e->task_index = m.task_index;
  }

  void OnEpisode(const episode_t& m, int64_t log_us) {
    EpisodeTrace* e = Of(m.episode_id);
    if (!e) return;
    if (e->suite.empty()) e->suite = m.suite;
    if (e->task.empty()) e->task = m.task_name;
    if (m.event == episode_t::EVENT_START) {
      if (e->started) return;
      e->started = true;
      e->seed = m.seed;
      e->start_log_us = log_us;
    } else if (m.event == episode_t::EVENT_END) {
      if (e->ended) return;
      e->ended = true;
      e->success = m.success;
      e->reason = m.reason;
      e->steps = m.steps;
      e->end_log_us = log_us;
    } else {
      throw std::invalid_argument("unknown episode event");
    }
  }

  void OnCommand(const arm_command_t& m, int64_t log_us) {
    if (m.action_dim < 7 || static_cast<int>(m.action.size()) != m.action_dim) {
      throw std::invalid_argument("ARM_COMMAND without a 7-D action");
    }
    EpisodeTrace* e = Of(m.episode_id);
    if (!e || e->commands.count(m.tick)) return;
    e->commands[m.tick] = {m.tick, m.source, m.decision_id, m.action[6], log_us};
  }

  void OnChunk(const action_chunk_t& m, int64_t log_us) {
    EpisodeTrace* e = Of(m.episode_id);
    if (!e) return;
    for (const ChunkRecord& known : e->chunks) {
      if (known.decision_id == m.decision_id && known.source == m.source) return;  // re-sent
    }
    e->chunks.push_back({m.decision_id, m.source, m.observation_tick, m.num_executable, m.inference_us, log_us});
    (m.source == action_chunk_t::SOURCE_SLOW ? e->model_slow : e->model_fast) = m.model;
  }

  void OnBoundary(const boundary_t& m, int64_t log_us) {
    EpisodeTrace* e = Of(m.episode_id);
    if (!e) return;
    for (BoundaryRecord& known : e->boundaries) {
      if (known.decision_id == m.decision_id) {
        known.requests = std::max(known.requests, m.request_count);
        return;
      }
    }
    e->boundaries.push_back({m.tick, m.decision_id, m.previous_system, m.request_count, log_us});
  }

  void OnDecision(const switch_decision_t& m) {
    EpisodeTrace* e = Of(m.episode_id);
    if (!e || e->decisions.count(m.decision_id)) return;
    e->decisions[m.decision_id] = {m.decision_id, m.tick, m.system, m.fast_fusion_step != 0, m.q_values, m.algorithm};
  }

  void OnState(const robot_state_t& m) {
    if (m.num_arms < 1) throw std::invalid_argument("ROBOT_STATE without an arm");
    EpisodeTrace* e = Of(m.episode_id);
    if (e) e->states.emplace(m.tick, m);
  }

  void OnSimState(const sim_state_t& m) {
    EpisodeTrace* e = Of(m.episode_id);
    if (!e || e->sim_states.count(m.tick)) return;
    e->sim_states[m.tick] = {m.qpos, m.qvel};
  }

  std::vector<EpisodeTrace> TakeEpisodes() {
    std::vector<EpisodeTrace> traces;
    for (auto& [id, trace] : episodes_) traces.push_back(std::move(trace));
    return traces;
  }

 private:
  EpisodeTrace* Of(int64_t id) {
    if (id < 1) return nullptr;
    EpisodeTrace& trace = episodes_[id];
    trace.episode_id = id;
    return &trace;
  }

  std::map<int64_t, EpisodeTrace> episodes_;
};

}  // namespace

RunLog ReadRunLog(const std::string& log_path, const logger::LogDispatcher::Progress& progress) {
  TraceCollector traces;
  logger::LogDispatcher dispatcher;
  for (const std::string& channel : RigChannels()) dispatcher.Ignore(channel);
  dispatcher.Ignore("LCM_SELF_TEST");  // lcm-logger's own start-up probe
  using Event = lcm::LogEvent;
  dispatcher.On<task_t>(channels::kTask, [&](const task_t& m, const Event&) { traces.OnTask(m); });
  dispatcher.On<episode_t>(channels::kEpisode,
                           [&](const episode_t& m, const Event& event) { traces.OnEpisode(m, event.timestamp); });
  dispatcher.On<arm_command_t>(
      channels::kArmCommand, [&](const arm_command_t& m, const Event& event) { traces.OnCommand(m, event.timestamp); });
  const auto on_chunk = [&](const action_chunk_t& m, const Event& event) { traces.OnChunk(m, event.timestamp); };
  dispatcher.On<action_chunk_t>(channels::kActionSlow, on_chunk);
  dispatcher.On<action_chunk_t>(channels::kActionFast, on_chunk);
  dispatcher.On<boundary_t>(channels::kBoundary,
                            [&](const boundary_t& m, const Event& event) { traces.OnBoundary(m, event.timestamp); });
  dispatcher.On<switch_decision_t>(channels::kSwitchDecision,
                                   [&](const switch_decision_t& m, const Event&) { traces.OnDecision(m); });
  dispatcher.On<robot_state_t>(channels::kRobotState, [&](const robot_state_t& m, const Event&) { traces.OnState(m); });
  dispatcher.On<sim_state_t>(channels::kSimState, [&](const sim_state_t& m, const Event&) { traces.OnSimState(m); });
  RunLog run;
  run.read = dispatcher.Run(log_path, progress);
  run.episodes = traces.TakeEpisodes();
  return run;
}

}  // namespace ems::analysis
