#pragma once

#include <string>
#include <vector>

#include "learning/rl/nn.h"

namespace ems::learning::rl {

// One switcher transition between two decision boundaries (a semi-MDP step).
struct Transition {
  Vector state;       // normalised s_t (switcher_state.h)
  int action = 0;     // 0 fast, 1 slow
  double reward = 0;  // summed over the `steps` ticks the decision covered
  Vector next_state;  // s at the next boundary (or the episode's last state)
  bool done = false;  // no bootstrap from next_state
  int steps = 1;      // ticks covered; the bootstrap discount is gamma^steps
  // The slow calls the reward is priced for: an n-step transition spans several
  // decisions, and each slow one among them costs the price discounted to the first.
  // < 0 (the default): a one-step transition, its own action's call.
  double slow_calls = -1;
  double SlowCalls() const { return slow_calls >= 0 ? slow_calls : (action == 1 ? 1.0 : 0.0); }
};
// The reward with the slow call's price taken off.
inline double PricedReward(const Transition& t, double slow_call_cost) {
  return t.reward - slow_call_cost * t.SlowCalls();
}

// n-step returns over one episode's one-step transitions (in decision order): the k-th
// keeps state and action k and sums the rewards of decisions k..k+m-1, each discounted
// by gamma to the power of the ticks before it (m = min(n, what is left)); it
// bootstraps from decision k+m's state with gamma^(ticks of all m), done if the
// episode ended within them. n <= 0: Monte-Carlo, every transition runs to the
// episode's end (done, no bootstrap). n = 1 gives the transitions back unchanged.
std::vector<Transition> NStepTransitions(const std::vector<Transition>& one_step, int n, double gamma);

// A complete binary tree over `capacity` leaves holding the sum and the minimum of
// its subtrees: O(log n) update, total, and prefix-sum search. Leaves never set count
// 0 in sums and +inf in the minimum.
class SumTree {
 public:
  explicit SumTree(int capacity);
  void Set(int index, double priority);  // priority >= 0
  double Get(int index) const;
  double Total() const { return sum_[1]; }
  double Min() const { return min_[1]; }
  // The leaf i with cumsum(0..i-1) <= prefix < cumsum(0..i), for 0 <= prefix < Total();
  // never a zero-priority leaf (prefixes at or past the total give the last positive one).
  int Find(double prefix) const;
  int capacity() const { return capacity_; }

 private:
  int capacity_;
  int leaves_;  // power of two >= capacity
  std::vector<double> sum_, min_;
};

struct ReplayConfig {
  int capacity = 100000;                  // transitions kept (FIFO)
  bool prioritized = true;                // proportional PER; false: uniform sampling, weights 1
  double alpha = 0.6;                     // P(i) ~ p_i^alpha
  double beta_start = 0.4;                // importance-weight exponent, annealed linearly ...
  double beta_end = 1.0;                  // ... to this ...
  long long beta_anneal_updates = 20000;  // ... over this many updates
  double epsilon = 1e-6;                  // p_i = |delta_i| + epsilon

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("capacity", &capacity);
    archive->Visit("prioritized", &prioritized);
    archive->Visit("alpha", &alpha);
    archive->Visit("beta_start", &beta_start);
    archive->Visit("beta_end", &beta_end);
    archive->Visit("beta_anneal_updates", &beta_anneal_updates);
    archive->Visit("epsilon", &epsilon);
  }
};
nlohmann::json ToJson(const ReplayConfig& config);
ReplayConfig ReplayConfigFromJson(const nlohmann::json& j);
double AnnealedBeta(const ReplayConfig& config, long long update);

struct SampledBatch {
  std::vector<int> indices;
  Vector weights;  // importance weights (N P(i))^-beta / max_j (N P(j))^-beta; all 1 when uniform
};

// Experience replay, proportional prioritized (Schaul et al.) or uniform. New items get
// the largest priority seen so far; sampling is stratified (one draw per equal slice
// of the total priority).
class ReplayBuffer {
 public:
  explicit ReplayBuffer(ReplayConfig config);
  void Add(Transition transition);
  SampledBatch Sample(int batch_size, double beta, Rng& rng) const;
  // |TD error| per sampled index; stored as (|delta| + epsilon)^alpha.
  void UpdatePriorities(const std::vector<int>& indices, const Vector& abs_td_errors);
  double Probability(int index) const;  // P(index)
  const Transition& at(int index) const { return items_[index]; }
  int size() const { return static_cast<int>(items_.size()); }
  const ReplayConfig& config() const { return config_; }

  // Binary file: header, then every transition and priority (resume).
  void Save(const std::string& path) const;
  void Load(const std::string& path);  // throws std::runtime_error naming the file

 private:
  ReplayConfig config_;
  std::vector<Transition> items_;
  int next_ = 0;
  SumTree tree_;
  double max_priority_ = 1.0;  // raw |delta| + epsilon
};

}  // namespace ems::learning::rl
