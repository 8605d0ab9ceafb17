// slow_policy / fast_policy: hosts one Policy (any registered kind) in one slot.
// Infers only when the switcher selects this slot (or, in the fast slot, for the
// extra fusion step of a fast -> slow handoff), on the observation of the decision's
// tick, and publishes the chunk on ACTION_SLOW / ACTION_FAST.
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>

#include "ems/action_chunk_t.hpp"
#include "ems/camera_frame_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "lcmtypes/image_codec.h"
#include "learning/policy.h"
#include "learning/switcher.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/node/channels.h"
#include "lcmtypes/convert.h"
#include "procs/runtime/node/lcm_node.h"
#include "procs/runtime/node/process_config.h"

namespace ems::procs {
namespace {

constexpr const char* kUsage =
    R"(usage: ems_policy --lcm-url URL [--lcm-buses CH=PORT,...] --config FILE [--name NAME] [--print-config]

FILE: the slot's section as the launcher resolves it (the run folder's
config/slow_policy.json or fast_policy.json; procs/runtime/node/process_config.h,
PolicyProcessConfig): clock, slot, and policy {kind, executable, redundant,
noise_seed_offset, model, resync_every_inference, websocket}.
--print-config prints the defaults of that section as JSON (a file to start from).

Hosts one policy of a registered kind (expert, expert-resync, ems-model, torchscript,
websocket; learning/policy_registry.cc) in the slow or fast slot.
executable actions of each chunk are executed, redundant more are predicted for fusion
(the launcher's slow slot: 5 and 1; fast: 1 and 0). Lockstep infers on the decision
tick's observation; realtime on the newest one. websocket: the settings of kind
websocket (the experiment's slow_policy.websocket map; docs/remote_policies.md).
A model that reads the queue (manifest queued_inputs, ems train --read-queue) infers
once the fuser's FUSER_QUEUE of its decision is in too (while_waiting continue).
A failed inference (a remote server's error, a timeout) is logged and counted
(inference_errors in the status detail) and nothing is published: the fuser's
re-request of the decision tries again.
)";

class PolicyProcess {
 public:
  PolicyProcess(LcmNode& node, int8_t slot, std::unique_ptr<learning::Policy> policy, bool lockstep)
      : node_(node),
        slot_(slot),
        policy_(std::move(policy)),
        description_(policy_->description()),
        lockstep_(lockstep) {
    node_.Subscribe<task_t>(channels::kTask, [this](const task_t& m) { OnTask(m); });
    node_.Subscribe<switch_decision_t>(channels::kSwitchDecision,
                                       [this](const switch_decision_t& m) { OnDecision(m); });
    node_.Subscribe<robot_state_t>(channels::kRobotState, [this](const robot_state_t& m) {
      ArmOf(m, 0);  // validates the layout
      robot_state_ = m;
      TryInfer();
    });
    if (policy_->needs_sim_state()) {
      node_.Subscribe<sim_state_t>(channels::kSimState, [this](const sim_state_t& m) {
        sim_state_ = m;
        TryInfer();
      });
    }
    if (policy_->needs_images()) {
      node_.Subscribe<camera_frame_t>(channels::kCameras, [this](const camera_frame_t& m) {
        cameras_ = m;
        TryInfer();
      });
    }
    if (policy_->queued_inputs() > 0) {
      node_.Subscribe<action_chunk_t>(channels::kFuserQueue, [this](const action_chunk_t& m) {
        if (m.episode_id != episode_id_ || m.action_dim < 7 || m.action_dim % 7 != 0) {
          ++node_.status().stale_messages;
          return;
        }
        try {
          queue_ = QueuedActions{m.decision_id, FromMessage(m).values};
        } catch (const std::invalid_argument&) {  // ragged rows
          ++node_.status().stale_messages;
          return;
        }
        TryInfer();
      });
    }
  }

 private:
  const char* Channel() const { return slot_ == learning::kSystemSlow ? channels::kActionSlow : channels::kActionFast; }

  void OnTask(const task_t& m) {
    if (m.episode_id <= episode_id_) return;
    episode_id_ = m.episode_id;
    node_.status().episode_id = episode_id_;
    learning::EpisodeInfo info;
    info.episode_id = m.episode_id;
    info.suite = m.suite;
    info.task_name = m.task_name;
    info.instruction = m.instruction;
    info.seed = static_cast<uint64_t>(m.seed);
    info.max_steps = m.max_steps;
    policy_->StartEpisode(info);
    answered_.clear();
    pending_.reset();
    queue_.reset();
  }

  void OnDecision(const switch_decision_t& m) {
    if (m.episode_id != episode_id_) {
      ++node_.status().stale_messages;
      return;
    }
    const bool mine = m.system == slot_ || (slot_ == learning::kSystemFast && m.fast_fusion_step);
    if (!mine) return;
    const auto answered = answered_.find(m.decision_id);
    if (answered != answered_.end()) {  // a re-request: the chunk was lost somewhere
      node_.Publish(Channel(), answered->second);
      return;
    }
    pending_ = m;
    TryInfer();
  }

  // The tick of the observation to infer on, if complete: lockstep uses exactly the
  // decision's tick; realtime the newest tick at or after it (the world moved on while
  // the decision travelled).
  std::optional<int> ObservationTick(int decision_tick) const {
    if (!robot_state_ || robot_state_->episode_id != episode_id_) return std::nullopt;
    const int tick = robot_state_->tick;
    if (lockstep_ ? tick != decision_tick : tick < decision_tick) return std::nullopt;
    if (!HaveObservation(tick)) return std::nullopt;
    return tick;
  }

  bool HaveObservation(int tick) const {
    if (!robot_state_ || robot_state_->episode_id != episode_id_ || robot_state_->tick != tick) return false;
    if (policy_->needs_sim_state() &&
        (!sim_state_ || sim_state_->episode_id != episode_id_ || sim_state_->tick != tick)) {
      return false;
    }
    if (policy_->needs_images() && (!cameras_ || cameras_->episode_id != episode_id_ || cameras_->tick != tick)) {
      return false;
    }
    return true;
  }

  void TryInfer() {
    if (!pending_) return;
    const std::optional<int> tick = ObservationTick(pending_->tick);
    if (!tick) return;
    // A policy that reads the queue infers once the fuser's queue of this decision is in.
    const bool reads_queue = policy_->queued_inputs() > 0;
    if (reads_queue && (!queue_ || queue_->decision_id != pending_->decision_id)) return;
    learning::Observation observation;
    observation.episode_id = episode_id_;
    observation.tick = *tick;
    observation.robot = ArmOf(*robot_state_, 0);
    for (int arm = 1; arm < robot_state_->num_arms; ++arm)
      observation.further_arms.push_back(ArmOf(*robot_state_, arm));
    if (reads_queue) observation.queued_actions = queue_->values;
    if (policy_->needs_sim_state()) {
      observation.sim_qpos = sim_state_->qpos;
      observation.sim_qvel = sim_state_->qvel;
    }
    if (policy_->needs_images()) {
      for (int i = 0; i < cameras_->num_views; ++i) {
        const image_t& image = cameras_->images[i];
        observation.images.push_back(
            {cameras_->view_names[i], image.width, image.height, lcmtypes::DecodeImage(image)});
      }
    }
    const auto start = std::chrono::steady_clock::now();
    learning::ActionChunk chunk;
    try {
      chunk = policy_->Infer(observation);
    } catch (const std::exception& error) {
      // Counted, not fatal: the decision stays unanswered, so the fuser re-requests it
      // (and, after its re-requests run out, holds the arm and the episode is a fault).
      ++inference_errors_;
      node_.Log("inference failed for decision " + std::to_string(pending_->decision_id) + ": " + error.what());
      UpdateDetail();
      pending_.reset();
      return;
    }
    // Wall time of the whole call: for a remote policy, network and server included.
    const int64_t inference_us =
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - start).count();
    action_chunk_t message =
        ToMessage(chunk, episode_id_, *tick, pending_->decision_id, slot_, inference_us, description_);
    message.utime = robot_state_->utime;
    node_.Publish(Channel(), message);
    answered_[pending_->decision_id] = message;
    pending_.reset();
    UpdateDetail();
  }

  void UpdateDetail() {
    const std::string policy_detail = policy_->status_detail();
    node_.status().detail =
        "inference_errors=" + std::to_string(inference_errors_) + (policy_detail.empty() ? "" : " " + policy_detail);
  }

  LcmNode& node_;
  int8_t slot_;
  std::unique_ptr<learning::Policy> policy_;
  std::string description_;
  int64_t episode_id_ = -1;
  std::optional<switch_decision_t> pending_;
  std::map<int64_t, action_chunk_t> answered_;
  std::optional<robot_state_t> robot_state_;
  std::optional<sim_state_t> sim_state_;
  std::optional<camera_frame_t> cameras_;
  struct QueuedActions {
    int64_t decision_id;
    std::vector<float> values;  // row-major, the message's action_dim each
  };
  std::optional<QueuedActions> queue_;  // the fuser's queue at the newest decision (FUSER_QUEUE)
  bool lockstep_;
  int64_t inference_errors_ = 0;
};

}  // namespace
}  // namespace ems::procs

int main(int argc, char** argv) {
  using namespace ems;
  using namespace ems::procs;
  return ems::procs::RunMain("ems_policy", [&] {
    Flags flags(argc, argv, kUsage, {"lcm-url", "lcm-buses", "name", "config"}, {"print-config"});
    const auto settings_or_none = NodeSettings<PolicyProcessConfig>(flags, true);
    if (!settings_or_none) return 0;
    const PolicyProcessConfig& settings = *settings_or_none;
    if (settings.slot != "slow" && settings.slot != "fast") {
      throw std::invalid_argument("slot: expected slow or fast, got '" + settings.slot + "'");
    }
    RequireClock(settings.clock);
    const std::string& slot = settings.slot;
    const bool slow = slot == "slow";
    const learning::PolicyConfig& config = settings.policy;
    auto policy = learning::MakePolicy(config);
    // A hot standby waits here, LibTorch and its model loaded, until it is promoted.
    if (!AwaitPromotionIfStandby()) return 0;
    LcmNode node(flags.Get("name", slot + "_policy"), flags.Get("lcm-url", ""), flags.Get("lcm-buses", ""));
    node.Log("hosting " + policy->description());
    const bool lockstep = settings.clock == "lockstep";
    PolicyProcess process(node, slow ? learning::kSystemSlow : learning::kSystemFast, std::move(policy), lockstep);
    node.Run(nullptr, 0.05);
    return 0;
  });
}
