// fuser: owns the queue of executable actions. Publishes one ARM_COMMAND per tick
// from the queue; when the queue is empty it opens a decision boundary (BOUNDARY),
// waits for the switcher's decision and the chosen policy's chunk (re-requesting on a
// timeout), and fuses actions at handoffs.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/boundary_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "learning/action_fuser.h"
#include "learning/latency_model.h"
#include "learning/model_manifest.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/node/channels.h"
#include "lcmtypes/convert.h"
#include "procs/runtime/node/lcm_node.h"
#include "procs/runtime/node/process_config.h"
#include "robot/control_tick.h"

namespace ems::procs {
namespace {

constexpr const char* kUsage =
    R"(usage: ems_fuser --lcm-url URL [--lcm-buses CH=PORT,...] [--config FILE] [--print-config]

FILE: the fuser's section as the launcher resolves it (the run folder's
config/fuser.json; procs/runtime/node/process_config.h, FuserProcessConfig): clock,
fusion, rerequest_s, hold_after, slow_latency and fast_latency ({kind, mean_ms, std_ms,
min_ms, file, order, seed}), while_waiting, prefetch_ticks, fast_prefetch_ticks, overlap,
overlap_k. A key
left out keeps its default; without --config every key does.
--print-config prints the defaults of that section as JSON (a file to start from).

Lockstep: each ROBOT_STATE tick gets exactly one ARM_COMMAND; at a boundary the tick
waits for the decision and the chunk. After rerequest_s seconds (default 1.0) without them the
boundary is re-published (request_count + 1); after hold_after re-requests (default 10) the
tick is commanded HOLD (counted) and the request stays open. Realtime: a tick whose
queue is empty gets no command (the arm driver holds) while the boundary is open.
Modelled latency, lockstep: a decision whose system's modelled latency L exceeds the
50 ms control period delivers its chunk ceil(L / 50 ms) ticks after the boundary; the
ticks before are commanded WAIT (the arm holds, counted as idle ticks), the synchronous
baseline ("while_waiting: hold"). Draws are seeded by (seed, episode, decision): the
same run twice gives the same log. Realtime: a chunk whose L exceeds the period runs
from the first tick that starts L after the boundary was published, its ticks before
commanded WAIT (within the period it is absorbed, as in lockstep); a decision
whose real answer took longer than L runs as soon as it is complete and is counted as
a latency overrun (the status detail gives the count and the last real latency).
while_waiting continue: the arm keeps executing what the queue still holds while an
inference is pending, and WAITs only when it runs dry. A decision opens when the queue
holds prefetch_ticks actions or fewer (default 0: when it is empty), or
fast_prefetch_ticks when they are the fast system's (default -1: prefetch_ticks; 0 lets a
fast chunk run out before the next decision, as a fast call needs no prefetch when its
latency is absorbed within the tick); the tick waits
(in wall time) for the decision and chunks computed from its observation, which are
delivered d = ceil(L / 50 ms) ticks later: their first d actions are for ticks already
past and are dropped; the next ones overlap what the queue still holds and are merged
(overlap: incoming only, the default; a linear ramp; or ACT's exp(-k i) weights with
k = overlap_k, default 0.01), the motion entries only (the gripper is the incoming one).
slow_action_lead / fast_action_lead (the launcher sets them from each model's manifest,
action_lead): a chunk whose first action is for the tick that many after its
observation's drops only the actions for ticks past, d - lead; with d < lead the queue's
next lead - d actions run first, and if it holds fewer the arm holds (WAIT, idle) until
the chunk's first tick, as the model was told (counted as early in the status).
Under continue every boundary (and each re-request) is preceded by FUSER_QUEUE, an
action_chunk_t of the actions the queue still holds, for models that read the queue.
)";

class FuserProcess {
 public:
  FuserProcess(LcmNode& node, const FuserProcessConfig& settings, learning::FuserConfig config)
      : node_(node),
        lockstep_(settings.clock == "lockstep"),
        fusion_(config.fusion),
        continue_(config.deferred_delivery),
        prefetch_ticks_(settings.prefetch_ticks),
        fast_prefetch_ticks_(settings.fast_prefetch_ticks < 0 ? settings.prefetch_ticks : settings.fast_prefetch_ticks),
        slow_action_lead_(settings.slow_action_lead),
        fast_action_lead_(settings.fast_action_lead),
        fuser_(config),
        rerequest_s_(settings.rerequest_s),
        hold_after_(settings.hold_after),
        slow_latency_(settings.slow_latency),
        fast_latency_(settings.fast_latency) {
    action_dim_ = config.action_dim;
    last_gripper_.assign(action_dim_ / 7, -1.0f);
    if (!lockstep_ && continue_) {
      throw std::invalid_argument("--while-waiting continue is built for the lockstep clock only");
    }
    if (prefetch_ticks_ < 0) throw std::invalid_argument("prefetch_ticks must be >= 0");
    if (settings.fast_prefetch_ticks < -1) throw std::invalid_argument("fast_prefetch_ticks must be >= -1");
    if ((prefetch_ticks_ > 0 || fast_prefetch_ticks_ > 0) && !continue_)
      throw std::invalid_argument("prefetch_ticks and fast_prefetch_ticks need while_waiting continue");
    for (const int lead : {slow_action_lead_, fast_action_lead_}) {
      if (lead < 0 || lead > learning::kMaxActionLead) {
        throw std::invalid_argument("action leads must be in 0.." + std::to_string(learning::kMaxActionLead));
      }
      if (lead > 0 && !continue_) throw std::invalid_argument("an action lead > 0 needs while_waiting continue");
    }
    node_.Subscribe<robot_state_t>(channels::kRobotState, [this](const robot_state_t& m) { OnState(m); });
    node_.Subscribe<switch_decision_t>(channels::kSwitchDecision,
                                       [this](const switch_decision_t& m) { OnDecision(m); });
    node_.Subscribe<action_chunk_t>(channels::kActionSlow, [this](const action_chunk_t& m) { OnChunk(m); });
    node_.Subscribe<action_chunk_t>(channels::kActionFast, [this](const action_chunk_t& m) { OnChunk(m); });
  }

  void Periodic() {
    if (fuser_.open_decision() == 0 || MonotonicS() - boundary_sent_s_ < rerequest_s_) return;
    ++rerequests_;
    if (lockstep_ && pending_tick_ && request_count_ > hold_after_) {
      // Give the tick a HOLD so the world does not stall forever; the episode goes on.
      PublishCommand(*pending_tick_, arm_command_t::SOURCE_HOLD, HoldAction(), fuser_.open_decision());
      ++holds_;
      pending_tick_.reset();
    }
    ++request_count_;
    PublishBoundary();
  }

 private:
  void OnState(const robot_state_t& m) {
    if (m.episode_id != episode_id_) {
      if (m.episode_id < episode_id_) {
        ++node_.status().stale_messages;
        return;
      }
      episode_id_ = m.episode_id;
      node_.status().episode_id = episode_id_;
      fuser_.StartEpisode();
      last_commanded_tick_ = -1;
      pending_tick_.reset();
      last_command_.reset();
      last_gripper_.assign(last_gripper_.size(), -1.0f);
      deliver_tick_ = -1;
      lead_holds_ = 0;
      deliver_time_s_ = 0.0;
    }
    latest_state_tick_ = m.tick;
    if (m.tick <= last_commanded_tick_) {
      // The world re-published a tick it already has a command for: the command was
      // lost (e.g. the arm driver restarted). Send the same command again.
      if (lockstep_ && last_command_ && last_command_->tick == m.tick) {
        node_.Publish(channels::kArmCommand, *last_command_);
        ++resent_;
      }
      return;
    }
    pending_tick_ = m.tick;
    TryCommand();
  }

  void TryCommand() {
    if (!pending_tick_) return;
    if (continue_) {
      TryCommandContinuing();
      return;
    }
    const bool computing = lockstep_ ? *pending_tick_ < deliver_tick_ : MonotonicS() < deliver_time_s_;
    if (fuser_.HasAction() && computing) {
      // The chunk is still "being computed" in modelled time: the arm holds.
      PublishCommand(*pending_tick_, arm_command_t::SOURCE_WAIT, HoldAction(), delivered_decision_);
      ++idle_ticks_;
      pending_tick_.reset();
      return;
    }
    if (fuser_.HasAction()) {
      const learning::ExecutableAction next = fuser_.Pop();
      PublishCommand(*pending_tick_, next.source, next.action, next.decision_id);
      pending_tick_.reset();
      return;
    }
    if (fuser_.open_decision() == 0) {
      fuser_.OpenDecision();
      boundary_tick_ = *pending_tick_;
      request_count_ = 1;
      PublishBoundary();
    } else if (lockstep_ && request_count_ > hold_after_) {
      // Still no chunk after every re-request: hold each further tick at once.
      PublishCommand(*pending_tick_, arm_command_t::SOURCE_HOLD, HoldAction(), fuser_.open_decision());
      ++holds_;
      pending_tick_.reset();
      return;
    }
    if (!lockstep_) pending_tick_.reset();  // realtime: this tick goes without a command
  }

  // while_waiting: continue (lockstep). The tick of a boundary waits in wall time for the
  // decision and its chunks (the policies compute from this tick's observation), then
  // the old queue goes on until the modelled delivery tick.
  void TryCommandContinuing() {
    const int tick = *pending_tick_;
    if (fuser_.HasDelivery() && tick >= deliver_tick_) {
      // The chunk's first action is for the tick delivered_lead_ after its observation's.
      const learning::DeliveryCounts counts = fuser_.Deliver(tick - boundary_tick_ - delivered_lead_);
      stale_dropped_ += counts.stale;
      superseded_ += counts.superseded;
      early_ += counts.early;
      lead_holds_ = counts.early;  // the model was told the arm holds until its first action
    }
    if (fuser_.open_decision() == 0 && !fuser_.HasDelivery() &&
        fuser_.queue_size() <=
            static_cast<size_t>(fuser_.previous_system() == kFast ? fast_prefetch_ticks_ : prefetch_ticks_)) {
      fuser_.OpenDecision();
      boundary_tick_ = tick;
      request_count_ = 1;
      PublishBoundary();
      return;  // OnChunk comes back here when the decision is complete
    }
    if (fuser_.open_decision() != 0) {
      if (request_count_ > hold_after_) {
        PublishCommand(tick, arm_command_t::SOURCE_HOLD, HoldAction(), fuser_.open_decision());
        ++holds_;
        pending_tick_.reset();
      }
      return;
    }
    if (fuser_.HasAction() && lead_holds_ == 0) {
      const learning::ExecutableAction next = fuser_.Pop();
      PublishCommand(tick, next.source, next.action, next.decision_id);
    } else {
      // The queue ran dry before the modelled delivery, or before a leading chunk's first
      // tick: the arm holds (an idle tick).
      if (lead_holds_ > 0) --lead_holds_;
      PublishCommand(tick, arm_command_t::SOURCE_WAIT, HoldAction(), delivered_decision_);
      ++idle_ticks_;
    }
    pending_tick_.reset();
  }

  void OnDecision(const switch_decision_t& m) {
    if (m.episode_id != episode_id_ || !fuser_.OnDecision(m.decision_id, m.system)) {
      ++node_.status().stale_messages;
    }
  }

  void OnChunk(const action_chunk_t& m) {
    if (m.episode_id != episode_id_) {
      ++node_.status().stale_messages;
      return;
    }
    const int64_t open = fuser_.open_decision();
    const bool fast_step = fuser_.awaiting_chunks() && fuser_.FastFusionStepFor(kSlow);
    const std::string error = fuser_.OnChunk(m.decision_id, m.source, FromMessage(m));
    if (!error.empty()) {
      if (error.find("expected a finite value") != std::string::npos) {
        ++node_.status().rejected_actions;
      } else {
        ++node_.status().stale_messages;
        // A chunk for a decision that is no longer open: a duplicate, or an answer that
        // arrived after its re-request was answered (a late one on a slow network).
        if (open == 0 || m.decision_id < open) ++late_chunks_;
      }
      return;
    }
    if (open != 0 && fuser_.open_decision() == 0) OnDecisionComplete(open, fast_step);
    if (!pending_tick_ && !lockstep_ && latest_state_tick_ > last_commanded_tick_) pending_tick_ = latest_state_tick_;
    TryCommand();
  }

  // The decision's modelled latency: its system's draw (a fast -> slow handoff's extra
  // fast step runs beside the slow call, so the longer of the two).
  void OnDecisionComplete(int64_t decision_id, bool fast_step) {
    const bool slow = fuser_.previous_system() == kSlow;
    double latency_ms = (slow ? slow_latency_ : fast_latency_).SampleMs(episode_id_, decision_id);
    if (slow && fast_step) latency_ms = std::max(latency_ms, fast_latency_.SampleMs(episode_id_, decision_id));
    deliver_tick_ = boundary_tick_ + learning::LatencyTicks(latency_ms, robot::kControlPeriodMs);
    delivered_decision_ = decision_id;
    delivered_lead_ = slow ? slow_action_lead_ : fast_action_lead_;
    // Realtime: the chunk waits out what is left of L since the boundary went out; a
    // real answer slower than L is not hidden but counted.
    deliver_time_s_ = 0.0;
    const bool modelled =
        (slow ? slow_latency_ : fast_latency_).enabled() || (slow && fast_step && fast_latency_.enabled());
    if (!lockstep_ && modelled) {
      const double real_ms = 1000.0 * (MonotonicS() - boundary_opened_s_);
      if (real_ms >= latency_ms) {
        ++latency_overruns_;
        last_overrun_ms_ = real_ms;
      } else if (deliver_tick_ > boundary_tick_) {
        // As in lockstep, a latency within one control period is absorbed by the tick it
        // was asked in; a longer one holds the ticks that start before it is over.
        deliver_time_s_ = boundary_opened_s_ + latency_ms / 1000.0;
      }
    }
  }

  void PublishBoundary() {
    // continue: what the queue will still run first, for a policy that predicts past it
    // (sent before the boundary, and again with each re-request).
    if (continue_) {
      const int8_t source =
          fuser_.previous_system() == kSlow ? action_chunk_t::SOURCE_SLOW : action_chunk_t::SOURCE_FAST;
      action_chunk_t queue =
          ToMessage(fuser_.Queued(), episode_id_, boundary_tick_, fuser_.open_decision(), source, 0, "fuser queue");
      queue.utime = static_cast<int64_t>(boundary_tick_) * robot::kControlPeriodUs;
      node_.Publish(channels::kFuserQueue, queue);
    }
    boundary_t boundary{};
    boundary.utime = static_cast<int64_t>(boundary_tick_) * robot::kControlPeriodUs;
    boundary.episode_id = episode_id_;
    boundary.tick = boundary_tick_;
    boundary.decision_id = fuser_.open_decision();
    boundary.previous_system = fuser_.previous_system();
    boundary.request_count = request_count_;
    boundary.fusion_enabled = fusion_;
    node_.Publish(channels::kBoundary, boundary);
    boundary_sent_s_ = MonotonicS();
    if (request_count_ <= 1) boundary_opened_s_ = boundary_sent_s_;
  }

  // No motion, each arm's gripper as last commanded (7 entries per arm).
  std::vector<float> HoldAction() const {
    std::vector<float> hold(action_dim_, 0.0f);
    for (int g = 6; g < action_dim_; g += 7) hold[g] = last_gripper_[g / 7];
    return hold;
  }

  void PublishCommand(int tick, int8_t source, const std::vector<float>& action, int64_t decision_id) {
    arm_command_t command{};
    command.utime = static_cast<int64_t>(tick) * robot::kControlPeriodUs;
    command.episode_id = episode_id_;
    command.tick = tick;
    command.decision_id = decision_id;
    command.source = source;
    command.action_dim = static_cast<int32_t>(action.size());
    command.action = action;
    node_.Publish(channels::kArmCommand, command);
    last_command_ = command;
    last_commanded_tick_ = tick;
    for (size_t g = 6; g < action.size() && g / 7 < last_gripper_.size(); g += 7) last_gripper_[g / 7] = action[g];
    node_.status().detail =
        "fused=" + std::to_string(fuser_.fused_count()) + " rerequests=" + std::to_string(rerequests_) +
        " holds=" + std::to_string(holds_) + " resent=" + std::to_string(resent_) +
        " idle=" + std::to_string(idle_ticks_) + " stale_dropped=" + std::to_string(stale_dropped_) +
        " superseded=" + std::to_string(superseded_) + " early=" + std::to_string(early_) +
        " latency_overruns=" + std::to_string(latency_overruns_) + " late_chunks=" + std::to_string(late_chunks_);
    if (latency_overruns_ > 0) {
      char last[48];
      std::snprintf(last, sizeof(last), " (last %.1f ms)", last_overrun_ms_);
      node_.status().detail += last;
    }
  }

  LcmNode& node_;
  bool lockstep_;
  bool fusion_;
  bool continue_;                            // while_waiting: continue (deferred delivery)
  int prefetch_ticks_;                       // open the next decision when the queue holds this many actions or fewer
  int fast_prefetch_ticks_;                  // ... when they are the fast system's
  int slow_action_lead_, fast_action_lead_;  // ticks from a chunk's observation to its first action
  learning::ActionFuser fuser_;
  double rerequest_s_;
  int hold_after_;
  int64_t episode_id_ = -1;
  int last_commanded_tick_ = -1;
  int latest_state_tick_ = -1;
  std::optional<int> pending_tick_;
  std::optional<arm_command_t> last_command_;
  int action_dim_ = 7;
  std::vector<float> last_gripper_;  // per arm
  int boundary_tick_ = 0;
  int request_count_ = 0;
  double boundary_sent_s_ = 0.0;
  int64_t rerequests_ = 0, holds_ = 0, resent_ = 0, idle_ticks_ = 0, stale_dropped_ = 0, superseded_ = 0;
  learning::LatencyModel slow_latency_, fast_latency_;
  int deliver_tick_ = -1;           // lockstep: the first tick the completed decision's actions may run
  double deliver_time_s_ = 0.0;     // realtime: the monotonic time they may run from
  double boundary_opened_s_ = 0.0;  // when the open decision's boundary was first published
  int64_t late_chunks_ = 0;         // chunks for decisions already closed (duplicates, late answers)
  int64_t latency_overruns_ = 0;    // realtime: decisions whose real answer took longer than modelled
  double last_overrun_ms_ = 0.0;
  int64_t delivered_decision_ = 0;
  int delivered_lead_ = 0;  // the completed decision's system's action lead
  int64_t early_ = 0;       // ticks held before a leading chunk's first action because the queue ran dry
  int lead_holds_ = 0;      // such ticks still to hold (WAIT, idle) before the queue runs on
  static constexpr int8_t kSlow = learning::kSystemSlow;
  static constexpr int8_t kFast = learning::kSystemFast;
};

}  // namespace
}  // namespace ems::procs

int main(int argc, char** argv) {
  using namespace ems::procs;
  return ems::procs::RunMain("ems_fuser", [&] {
    Flags flags(argc, argv, kUsage, {"lcm-url", "lcm-buses", "name", "config"}, {"print-config"});
    const auto settings_or_none = NodeSettings<FuserProcessConfig>(flags);
    if (!settings_or_none) return 0;
    const FuserProcessConfig& settings = *settings_or_none;
    RequireClock(settings.clock);
    if (settings.while_waiting != "hold" && settings.while_waiting != "continue") {
      throw std::invalid_argument("while_waiting: expected hold or continue, got '" + settings.while_waiting + "'");
    }
    ems::learning::FuserConfig config;
    config.fusion = settings.fusion;
    config.deferred_delivery = settings.while_waiting == "continue";
    config.overlap = ems::learning::ParseOverlapMerge(settings.overlap);
    config.ensemble_k = settings.overlap_k;
    if (settings.action_dim < 7 || settings.action_dim % 7 != 0) {
      throw std::invalid_argument("action_dim: 7 per arm, got " + std::to_string(settings.action_dim));
    }
    config.action_dim = settings.action_dim;
    // The launcher numbers respawns; a restarted fuser's decision ids never repeat the
    // earlier incarnation's (whose answers the switcher and the policies cache by id).
    const char* incarnation = std::getenv("EMS_INCARNATION");
    config.first_decision_id = ems::learning::FirstDecisionId(incarnation ? std::atoll(incarnation) : 0);
    LcmNode node(flags.Get("name", "fuser"), flags.Get("lcm-url", ""), flags.Get("lcm-buses", ""));
    FuserProcess process(node, settings, config);
    node.Run([&] { process.Periodic(); }, 0.01);
    return 0;
  });
}
