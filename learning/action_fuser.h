#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "learning/action_chunk.h"
#include "learning/switcher.h"

namespace ems::learning {

constexpr int8_t kSourceFused = 2;   // arm_command_t::SOURCE_FUSED
constexpr size_t kArmActionDim = 7;  // per arm: dx dy dz droll dpitch dyaw gripper

// How a delivered chunk's actions meet what the queue still holds for the same ticks
// (modelled latency with `while_waiting: continue`, issue 13): the incoming actions only,
// a linear ramp from the old to the new, or ACT's temporal-ensembling weights
// (exp(-k i), the older prediction first).
enum class OverlapMerge { kIncoming, kLinear, kExponential };
const char* OverlapMergeName(OverlapMerge merge);
// Throws std::invalid_argument for a name other than incoming, linear or exponential.
OverlapMerge ParseOverlapMerge(const std::string& name);

struct FuserConfig {
  bool fusion = true;  // average actions at handoffs (off for the ablation)
  int action_dim = 7;  // 7 per arm
  // Decision ids of an episode are first_decision_id, +1, ...: a restarted fuser starts
  // past every id its earlier incarnation used, so no answer cached for an old decision
  // (by the switcher or a policy) is taken for a new one.
  int64_t first_decision_id = 1;
  // Deferred delivery: a completed decision's actions wait until Deliver() (the fuser
  // process calls it at the tick its modelled inference ends) instead of joining the
  // queue at once; meanwhile the queue keeps executing what it holds.
  bool deferred_delivery = false;
  OverlapMerge overlap = OverlapMerge::kIncoming;
  double ensemble_k = 0.01;  // OverlapMerge::kExponential
};

// What one Deliver() did with the actions of a decision and of the queue.
struct DeliveryCounts {
  int stale = 0;  // incoming actions for ticks already past, dropped
  int superseded =
      0;           // queued actions replaced by incoming ones (OverlapMerge::kIncoming) or past the incoming horizon
  int merged = 0;  // ticks where an old and an incoming action were blended
  int early = 0;   // ticks between the queue's end and the incoming chunk's first (a dry queue)
};

// The first decision id of a fuser's incarnation k (0 = first start, k = k-th respawn).
constexpr int64_t kDecisionIdsPerIncarnation = 1000000;
inline int64_t FirstDecisionId(int64_t incarnation) { return incarnation * kDecisionIdsPerIncarnation + 1; }

// One executable action with the system that produced it.
struct ExecutableAction {
  std::vector<float> action;
  int8_t source = kSystemFast;  // kSystemFast, kSystemSlow or kSourceFused
  int64_t decision_id = 0;
};

// The fuser's logic: the queue of executable actions, decision boundaries (the queue
// is empty), and fusion at handoffs (DESIGN.md §1):
//  - slow -> fast: the slow chunk's redundant action is averaged with the fast
//    policy's first action from the newest observation;
//  - fast -> slow: the fast policy runs one extra step, averaged with the slow chunk's
//    first action.
// Only the motion entries are averaged: the gripper entry (the last of each arm's 7)
// comes from the incoming system.
// Transport-free: the fuser process feeds it decisions and chunks from LCM.
class ActionFuser {
 public:
  explicit ActionFuser(FuserConfig config = {});

  void StartEpisode();
  bool HasAction() const { return !queue_.empty(); }
  size_t queue_size() const { return queue_.size(); }
  // The queued actions in the order they run, as one chunk (all executable).
  ActionChunk Queued() const;
  // Deferred delivery only: a completed decision's actions await Deliver().
  bool HasDelivery() const { return delivery_ready_; }
  // Deferred delivery: aligns the completed decision's actions to now. `stale` is the
  // number of its actions for ticks already past: the ticks since the observation they
  // were computed from, less the model's action lead (ModelManifest::action_lead). Those
  // are dropped; the next ones overlap what the queue still holds and are merged per
  // config.overlap; the rest follow. Queued actions past the incoming ones are dropped.
  // A negative `stale` (a chunk that starts -stale ticks from now) keeps the queue's
  // first -stale actions ahead of it; if the queue holds fewer, the shortfall is counted
  // (early) and the chunk follows the queue at once (the fuser process holds those ticks).
  DeliveryCounts Deliver(int stale);
  // The next action; the queue must not be empty.
  ExecutableAction Pop();

  // Opens a boundary (queue empty): returns its decision id (first_decision_id, +1, ...
  // per episode).
  int64_t OpenDecision();
  bool awaiting_decision() const { return open_decision_ != 0 && !decision_.has_value(); }
  bool awaiting_chunks() const { return open_decision_ != 0 && decision_.has_value(); }
  int64_t open_decision() const { return open_decision_; }
  int8_t previous_system() const { return previous_system_; }
  // Whether a fast -> slow handoff now needs the fast policy's extra step.
  bool FastFusionStepFor(int8_t system) const;

  // Returns false (and leaves state unchanged) for a decision that is not the open one.
  bool OnDecision(int64_t decision_id, int8_t system);
  // Accepts a chunk for the open decision; when all awaited chunks are in, fills the
  // queue and closes the decision. Returns an error message for a refused chunk
  // (wrong decision, invalid values), empty otherwise.
  std::string OnChunk(int64_t decision_id, int8_t source, const ActionChunk& chunk);

  int64_t fused_count() const { return fused_count_; }

 private:
  void Complete();

  FuserConfig config_;
  std::deque<ExecutableAction> queue_;
  std::deque<ExecutableAction> incoming_;             // deferred delivery: the completed decision's actions
  bool delivery_ready_ = false;                       // a completed decision awaits Deliver() (incoming_ may be empty)
  std::optional<std::vector<float>> redundant_slow_;  // the slow chunk's action past its horizon
  int8_t previous_system_ = kSystemNone;
  int64_t next_decision_id_ = 1;
  int64_t open_decision_ = 0;
  std::optional<int8_t> decision_;
  bool needs_fast_step_ = false;
  std::optional<ActionChunk> slow_chunk_;
  std::optional<ActionChunk> fast_chunk_;
  int64_t fused_count_ = 0;
};

}  // namespace ems::learning
