#include "learning/action_fuser.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ems::learning {

namespace {

std::vector<float> Row(const ActionChunk& chunk, int index) {
  return std::vector<float>(chunk.Row(index), chunk.Row(index) + chunk.action_dim);
}

// The handoff action: the motion entries averaged, the gripper taken from the incoming
// system. A gripper is a decision (open or closed), and the mean of "close" and "open"
// is a half-closed grip that drops objects.
// `weight` is the incoming action's share of the motion entries.
std::vector<float> Blend(const std::vector<float>& incoming, const std::vector<float>& outgoing, double weight) {
  std::vector<float> out(incoming.size());
  for (size_t i = 0; i < incoming.size(); ++i) {
    const bool gripper = i % kArmActionDim == kArmActionDim - 1;
    out[i] = gripper ? incoming[i] : static_cast<float>(weight * incoming[i] + (1.0 - weight) * outgoing[i]);
  }
  return out;
}

std::vector<float> Fuse(const std::vector<float>& incoming, const std::vector<float>& outgoing) {
  return Blend(incoming, outgoing, 0.5);
}

}  // namespace

const char* OverlapMergeName(OverlapMerge merge) {
  switch (merge) {
    case OverlapMerge::kIncoming:
      return "incoming";
    case OverlapMerge::kLinear:
      return "linear";
    case OverlapMerge::kExponential:
      return "exponential";
  }
  return "?";
}

OverlapMerge ParseOverlapMerge(const std::string& name) {
  for (const OverlapMerge merge : {OverlapMerge::kIncoming, OverlapMerge::kLinear, OverlapMerge::kExponential}) {
    if (name == OverlapMergeName(merge)) return merge;
  }
  throw std::invalid_argument("overlap must be incoming, linear or exponential, got '" + name + "'");
}

ActionFuser::ActionFuser(FuserConfig config) : config_(config), next_decision_id_(config.first_decision_id) {}

void ActionFuser::StartEpisode() {
  queue_.clear();
  incoming_.clear();
  delivery_ready_ = false;
  redundant_slow_.reset();
  previous_system_ = kSystemNone;
  next_decision_id_ = config_.first_decision_id;
  open_decision_ = 0;
  decision_.reset();
  slow_chunk_.reset();
  fast_chunk_.reset();
  needs_fast_step_ = false;
  fused_count_ = 0;
}

ExecutableAction ActionFuser::Pop() {
  if (queue_.empty()) throw std::logic_error("ActionFuser::Pop on an empty queue");
  ExecutableAction next = std::move(queue_.front());
  queue_.pop_front();
  return next;
}

int64_t ActionFuser::OpenDecision() {
  if (open_decision_ != 0) return open_decision_;
  open_decision_ = next_decision_id_++;
  decision_.reset();
  slow_chunk_.reset();
  fast_chunk_.reset();
  return open_decision_;
}

bool ActionFuser::FastFusionStepFor(int8_t system) const {
  return config_.fusion && system == kSystemSlow && previous_system_ == kSystemFast;
}

bool ActionFuser::OnDecision(int64_t decision_id, int8_t system) {
  if (decision_id != open_decision_ || open_decision_ == 0 || decision_.has_value()) return false;
  if (system != kSystemFast && system != kSystemSlow) return false;
  decision_ = system;
  needs_fast_step_ = FastFusionStepFor(system);
  return true;
}

std::string ActionFuser::OnChunk(int64_t decision_id, int8_t source, const ActionChunk& chunk) {
  if (!awaiting_chunks() || decision_id != open_decision_) {
    return "chunk for decision " + std::to_string(decision_id) + " while decision " + std::to_string(open_decision_) +
           " is open";
  }
  const std::string invalid = ValidateChunk(chunk, config_.action_dim);
  if (!invalid.empty()) return invalid;
  if (source == kSystemSlow) {
    if (*decision_ != kSystemSlow) return "slow chunk for a fast decision";
    slow_chunk_ = chunk;
  } else if (source == kSystemFast) {
    if (*decision_ == kSystemSlow && !needs_fast_step_) return "fast chunk for a slow decision";
    fast_chunk_ = chunk;
  } else {
    return "unknown chunk source " + std::to_string(source);
  }
  const bool complete = *decision_ == kSystemFast ? fast_chunk_.has_value()
                                                  : slow_chunk_.has_value() && (!needs_fast_step_ || fast_chunk_);
  if (complete) Complete();
  return "";
}

void ActionFuser::Complete() {
  const int8_t system = *decision_;
  const int64_t id = open_decision_;
  std::deque<ExecutableAction>& out = config_.deferred_delivery ? incoming_ : queue_;
  delivery_ready_ = config_.deferred_delivery;
  if (system == kSystemFast) {
    const ActionChunk& fast = *fast_chunk_;
    int first = 0;
    if (config_.fusion && previous_system_ == kSystemSlow && redundant_slow_) {
      out.push_back({Fuse(Row(fast, 0), *redundant_slow_), kSourceFused, id});
      ++fused_count_;
      first = 1;
    }
    for (int i = first; i < fast.num_executable; ++i) out.push_back({Row(fast, i), kSystemFast, id});
    redundant_slow_.reset();
  } else {
    const ActionChunk& slow = *slow_chunk_;
    int first = 0;
    if (needs_fast_step_) {
      out.push_back({Fuse(Row(slow, 0), Row(*fast_chunk_, 0)), kSourceFused, id});
      ++fused_count_;
      first = 1;
    }
    for (int i = first; i < slow.num_executable; ++i) out.push_back({Row(slow, i), kSystemSlow, id});
    if (slow.num_actions() > slow.num_executable) {
      redundant_slow_ = Row(slow, slow.num_executable);
    } else {
      redundant_slow_.reset();
    }
  }
  previous_system_ = system;
  open_decision_ = 0;
  decision_.reset();
  slow_chunk_.reset();
  fast_chunk_.reset();
  needs_fast_step_ = false;
}

ActionChunk ActionFuser::Queued() const {
  ActionChunk chunk;
  chunk.action_dim = config_.action_dim;
  chunk.num_executable = static_cast<int>(queue_.size());
  for (const ExecutableAction& queued : queue_) {
    chunk.values.insert(chunk.values.end(), queued.action.begin(), queued.action.end());
  }
  return chunk;
}

DeliveryCounts ActionFuser::Deliver(int stale) {
  if (!HasDelivery()) throw std::logic_error("ActionFuser::Deliver without a completed decision");
  DeliveryCounts counts;
  counts.stale = std::min<int>(std::max(stale, 0), static_cast<int>(incoming_.size()));
  incoming_.erase(incoming_.begin(), incoming_.begin() + counts.stale);
  // Queued actions for the ticks before the incoming chunk's first one run first.
  const size_t ahead = std::min(static_cast<size_t>(std::max(-stale, 0)), queue_.size());
  counts.early = std::max(-stale, 0) - static_cast<int>(ahead);
  const size_t overlap = std::min(queue_.size() - ahead, incoming_.size());
  if (config_.overlap != OverlapMerge::kIncoming) {
    const double k_weight = std::exp(-config_.ensemble_k);  // ACT: the newer prediction's weight
    for (size_t j = 0; j < overlap; ++j) {
      // Weight of the incoming action at the j-th overlapping tick.
      const double w = config_.overlap == OverlapMerge::kLinear ? static_cast<double>(j + 1) / (overlap + 1)
                                                                : k_weight / (1.0 + k_weight);
      incoming_[j].action = Blend(incoming_[j].action, queue_[ahead + j].action, w);
      incoming_[j].source = kSourceFused;
      ++fused_count_;
    }
    counts.merged = static_cast<int>(overlap);
  }
  counts.superseded = static_cast<int>(queue_.size() - ahead) - counts.merged;
  queue_.resize(ahead);
  queue_.insert(queue_.end(), incoming_.begin(), incoming_.end());
  incoming_.clear();
  delivery_ready_ = false;
  return counts;
}

}  // namespace ems::learning
