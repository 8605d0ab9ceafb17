#include "learning/switcher.h"

#include "learning/learned_switcher.h"
#include "learning/registry.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace ems::learning {

namespace {

class ConstantSwitcher : public Switcher {
 public:
  ConstantSwitcher(int8_t system, std::string name) : system_(system), name_(std::move(name)) {}
  void StartEpisode() override {}
  SwitchOutput Decide(const SwitchInput&) override { return {system_, {}, {}}; }
  std::string algorithm() const override { return name_; }

 private:
  int8_t system_;
  std::string name_;
};

// Slow once every k chunk-slots, as FiS-VLA's fixed schedule: one slow chunk of N
// actions, then (k - 1) * N single fast actions. k = 4, N = 5 gives rho_sw = 5/15.
class EveryKSwitcher : public Switcher {
 public:
  explicit EveryKSwitcher(const SwitcherConfig& config)
      : period_ticks_(config.every_k * config.slow_chunk_length), every_k_(config.every_k) {}
  void StartEpisode() override { last_slow_tick_ = -1; }
  // A cycle is k chunk-slots of the slow chunk's length in ticks: slow at the first
  // boundary of each, fast until the cycle is over, whatever the fast chunk's length
  // (one tick per fast chunk: 1 slow decision then (k - 1) x slow_chunk_length fast ones).
  SwitchOutput Decide(const SwitchInput& input) override {
    if (last_slow_tick_ < 0 || input.tick - last_slow_tick_ >= period_ticks_) {
      last_slow_tick_ = input.tick;
      return {kSystemSlow, {}, {}};
    }
    return {kSystemFast, {}, {}};
  }
  std::string algorithm() const override { return "every-" + std::to_string(every_k_); }

 private:
  int period_ticks_;
  int every_k_;
  int last_slow_tick_ = -1;
};

// Slow with probability p at each boundary, independently: a behaviour policy for
// offline RL data that tries both systems in every phase. The draw is a hash of the
// seed, the episode (world seed, task) and the decision id, so an episode repeats its
// decisions exactly whichever run or collection set it is in.
// With a list of chances, each episode draws one of them the same way (without the
// decision id), so the episode's whole run of decisions shares it.
class RandomSwitcher : public Switcher {
 public:
  explicit RandomSwitcher(const SwitcherConfig& config)
      : p_(config.slow_probability), mixture_(config.slow_probabilities), seed_(config.seed) {}
  void StartEpisode() override {}
  SwitchOutput Decide(const SwitchInput& input) override {
    uint64_t episode = Mix(seed_);
    episode = Mix(episode ^ static_cast<uint64_t>(input.episode_seed));
    episode = Mix(episode ^ static_cast<uint64_t>(input.task_index));
    const double p = mixture_.empty() ? p_ : mixture_[Mix(episode ^ 0x6d69787475726521ull) % mixture_.size()];
    const uint64_t z = Mix(episode ^ static_cast<uint64_t>(input.decision_id));
    const double u = static_cast<double>(z >> 11) * 0x1.0p-53;  // uniform in [0, 1)
    return {u < p ? kSystemSlow : kSystemFast, {}, {}};
  }
  std::string algorithm() const override {
    std::string name = "random-";
    char value[16];
    for (size_t i = 0; i < std::max<size_t>(1, mixture_.size()); ++i) {
      std::snprintf(value, sizeof(value), "%.2f", mixture_.empty() ? p_ : mixture_[i]);
      name += (i ? "/" : "") + std::string(value);
    }
    return name;
  }

 private:
  static uint64_t Mix(uint64_t z) {  // splitmix64's step and finaliser
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double p_;
  std::vector<double> mixture_;
  uint64_t seed_;
};

}  // namespace

const std::vector<SwitcherKind>& SwitcherKinds() {
  static const std::vector<SwitcherKind> kinds = {
      {"always-fast", "System 1 only",
       [](const SwitcherConfig&) { return std::make_unique<ConstantSwitcher>(kSystemFast, "always-fast"); }},
      {"always-slow", "System 2 only",
       [](const SwitcherConfig&) { return std::make_unique<ConstantSwitcher>(kSystemSlow, "always-slow"); }},
      {"every-k", "slow once every k chunk-slots (k = 4: the published fixed baseline)",
       [](const SwitcherConfig& config) {
         if (config.every_k < 1) throw std::invalid_argument("every-k switcher: every_k must be >= 1");
         if (config.slow_chunk_length < 1) {
           throw std::invalid_argument("every-k switcher: slow_chunk_length must be >= 1");
         }
         return std::make_unique<EveryKSwitcher>(config);
       }},
      {"random", "slow with probability slow_probability at each boundary, seeded (behaviour data for offline RL)",
       [](const SwitcherConfig& config) {
         if (!(config.slow_probability >= 0 && config.slow_probability <= 1)) {
           throw std::invalid_argument("random switcher: slow_probability must be in [0, 1]");
         }
         for (const double p : config.slow_probabilities) {
           if (!(p >= 0 && p <= 1))
             throw std::invalid_argument("random switcher: every slow_probabilities entry must be in [0, 1]");
         }
         return std::make_unique<RandomSwitcher>(config);
       }},
      {"dqn", "enhanced DQN (learning/rl): a trained model folder, or learning online into train_dir", MakeDqnSwitcher},
      {"iql", "offline IQL (learning/rl): a trained model folder", MakeIqlSwitcher},
  };
  return kinds;
}

std::unique_ptr<Switcher> MakeSwitcher(const SwitcherConfig& config) {
  if (config.slow_bias != 0 && config.kind != "dqn" && config.kind != "iql") {
    throw std::invalid_argument("switcher: slow_bias shifts a learned switcher's scores; kind '" + config.kind +
                                "' has none");
  }
  return FindKind(SwitcherKinds(), config.kind, "switcher").make(config);
}

}  // namespace ems::learning
