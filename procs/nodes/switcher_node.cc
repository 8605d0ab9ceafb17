// switcher: answers every BOUNDARY with a SWITCH_DECISION from the configured
// algorithm, deciding on the robot state of the boundary's tick. Re-requests of a
// decided boundary get the same answer.
#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "ems/arm_command_t.hpp"
#include "ems/boundary_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "learning/switcher.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/node/channels.h"
#include "lcmtypes/convert.h"
#include "procs/runtime/node/lcm_node.h"
#include "procs/runtime/node/process_config.h"

namespace ems::procs {
namespace {

constexpr const char* kUsage =
    R"(usage: ems_switcher --lcm-url URL [--lcm-buses CH=PORT,...] [--config FILE] [--print-config]

FILE: the switcher's section as the launcher resolves it (the run folder's
config/switcher.json, learning::SwitcherConfig): kind, every_k, slow_chunk_length,
slow_probability, slow_probabilities, seed, model, train_dir. A key left out keeps its
default; without --config every key does (always-fast).
--print-config prints the defaults of that section as JSON (a file to start from).

Kinds: always-fast, always-slow, every-k (slow once every every_k chunk-slots of
slow_chunk_length actions; 4 and 5 are the published fixed baseline), random (slow with
chance slow_probability at each boundary; with slow_probabilities, each episode draws its
chance from them; seeded), dqn (model: a trained model folder; train_dir: learn online
into that folder, as `ems train switcher --algo dqn` sets up), iql (model: a trained
model folder).
)";

class SwitcherProcess {
 public:
  SwitcherProcess(LcmNode& node, std::unique_ptr<learning::Switcher> switcher)
      : node_(node), switcher_(std::move(switcher)) {
    node_.Subscribe<task_t>(channels::kTask, [this](const task_t& m) { tasks_[m.episode_id] = m; });
    node_.Subscribe<robot_state_t>(channels::kRobotState, [this](const robot_state_t& m) { OnState(m); });
    node_.Subscribe<boundary_t>(channels::kBoundary, [this](const boundary_t& m) { OnBoundary(m); });
    node_.Subscribe<episode_t>(channels::kEpisode, [this](const episode_t& m) { OnEpisode(m); });
    // Idle ticks (the arm waiting for a modelled inference), for a reward that charges them.
    node_.Subscribe<arm_command_t>(channels::kArmCommand, [this](const arm_command_t& m) {
      if (m.episode_id == episode_id_ && m.source == arm_command_t::SOURCE_WAIT) idle_ticks_.insert(m.tick);
    });
  }

  void Periodic() {
    // A boundary whose tick's state never came: decide on the newest state we have.
    if (pending_ && latest_state_ && MonotonicS() - pending_since_s_ > 0.5) Decide(*pending_);
  }

 private:
  void StartEpisodeIfNew(int64_t episode_id) {
    if (episode_id <= episode_id_) return;
    episode_id_ = episode_id;
    node_.status().episode_id = episode_id;
    switcher_->StartEpisode();
    // Older episodes' messages are refused from now on (Admit): what was kept for them goes.
    tasks_.erase(tasks_.begin(), tasks_.lower_bound(episode_id));
    ended_.erase(ended_.begin(), ended_.lower_bound(episode_id));
    decisions_.clear();
    idle_ticks_.clear();
    pending_.reset();
    latest_state_.reset();
  }

  // Messages of an older episode are stale; a newer episode starts only once the runner
  // has announced it (TASK, re-sent every second for restarted processes), so a forged
  // but well-formed message of an episode nobody runs cannot end the running one.
  bool Admit(int64_t episode_id) {
    if (episode_id < episode_id_ || (episode_id > episode_id_ && !tasks_.count(episode_id))) {
      ++node_.status().stale_messages;
      return false;
    }
    StartEpisodeIfNew(episode_id);
    return true;
  }

  void OnState(const robot_state_t& m) {
    if (!Admit(m.episode_id)) return;
    ArmOf(m, 0);  // validates the layout before we keep it
    latest_state_ = m;
    if (pending_ && pending_->tick == m.tick) Decide(*pending_);
  }

  // A learning switcher trains on the episode's outcome (once per episode).
  void OnEpisode(const episode_t& m) {
    if (m.event != episode_t::EVENT_END || ended_.count(m.episode_id) || !Admit(m.episode_id)) return;
    ended_.insert(m.episode_id);
    learning::SwitchEpisodeEnd end;
    end.steps = m.steps;
    end.success = m.success;
    end.reason = m.reason;
    end.task = m.task_name;
    end.last.tick = m.steps;
    const auto task = tasks_.find(m.episode_id);
    end.last.max_steps = task != tasks_.end() ? task->second.max_steps : 0;
    end.last.task_index = task != tasks_.end() ? task->second.task_index : -1;
    if (latest_state_) {
      end.last.SetArms(ArmsOf(*latest_state_));
    } else {  // no state this episode: default ones, as many arms as the switcher reads
      end.last.further_arms.resize(std::max(0, switcher_->state_arms() - 1));
    }
    end.idle_ticks.assign(idle_ticks_.begin(), idle_ticks_.end());
    switcher_->EndEpisode(end);
    // At once, not at the next heartbeat: the runner ends the run on it (--await-learner).
    node_.status().detail = "learnt_through=" + std::to_string(m.episode_id);
    node_.PublishStatus();
  }

  void OnBoundary(const boundary_t& m) {
    if (!Admit(m.episode_id)) return;
    const auto known = decisions_.find(m.decision_id);
    if (known != decisions_.end()) {
      node_.Publish(channels::kSwitchDecision, known->second);
      return;
    }
    pending_ = m;
    pending_since_s_ = MonotonicS();
    if (latest_state_ && latest_state_->tick == m.tick) Decide(m);
  }

  void Decide(const boundary_t& boundary) {
    learning::SwitchInput input;
    input.decision_id = boundary.decision_id;
    input.tick = boundary.tick;
    const auto task = tasks_.find(boundary.episode_id);
    if (task != tasks_.end()) {
      input.max_steps = task->second.max_steps;
      input.episode_seed = task->second.seed;
      input.task_index = task->second.task_index;
    }
    input.previous_system = boundary.previous_system;
    input.SetArms(ArmsOf(*latest_state_));  // the layout reads the arms it was trained for
    learning::SwitchOutput output;
    try {
      output = switcher_->Decide(input);
    } catch (const std::invalid_argument& error) {  // e.g. a state of other arms than the layout's
      ++node_.status().bad_messages;
      node_.Log("cannot decide at tick " + std::to_string(boundary.tick) + ": " + error.what());
      pending_.reset();
      return;
    }
    switch_decision_t decision{};
    decision.utime = boundary.utime;
    decision.episode_id = boundary.episode_id;
    decision.tick = boundary.tick;
    decision.decision_id = boundary.decision_id;
    decision.system = output.system;
    decision.previous_system = boundary.previous_system;
    decision.fast_fusion_step = boundary.fusion_enabled && output.system == learning::kSystemSlow &&
                                boundary.previous_system == learning::kSystemFast;
    decision.num_q = static_cast<int32_t>(output.q_values.size());
    decision.q_values = output.q_values;
    decision.state_dim = static_cast<int32_t>(output.state.size());
    decision.state = output.state;
    decision.algorithm = switcher_->algorithm();
    decisions_[boundary.decision_id] = decision;
    node_.Publish(channels::kSwitchDecision, decision);
    pending_.reset();
  }

  LcmNode& node_;
  std::unique_ptr<learning::Switcher> switcher_;
  int64_t episode_id_ = -1;
  std::map<int64_t, task_t> tasks_;  // per episode id from the running one on, from the task channel
  std::map<int64_t, switch_decision_t> decisions_;
  std::set<int64_t> ended_;   // episodes from the running one on whose end was learnt from
  std::set<int> idle_ticks_;  // this episode's WAIT ticks
  std::optional<boundary_t> pending_;
  double pending_since_s_ = 0.0;
  std::optional<robot_state_t> latest_state_;
};

}  // namespace
}  // namespace ems::procs

int main(int argc, char** argv) {
  using namespace ems::procs;
  return ems::procs::RunMain("ems_switcher", [&] {
    Flags flags(argc, argv, kUsage, {"lcm-url", "lcm-buses", "name", "config"}, {"print-config"});
    const auto config_or_none = NodeSettings<ems::learning::SwitcherConfig>(flags);
    if (!config_or_none) return 0;
    const ems::learning::SwitcherConfig& config = *config_or_none;
    auto switcher = ems::learning::MakeSwitcher(config);
    LcmNode node(flags.Get("name", "switcher"), flags.Get("lcm-url", ""), flags.Get("lcm-buses", ""));
    ems::learning::Switcher& algorithm = *switcher;
    SwitcherProcess process(node, std::move(switcher));
    node.Run([&] { process.Periodic(); }, 0.02);
    algorithm.Stop();  // a learning switcher checkpoints before the process exits
    return 0;
  });
}
