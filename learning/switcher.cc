#include "learning/switcher.h"

#include "learning/learned_switcher.h"
#include "learning/registry.h"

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
      : fast_decisions_per_cycle_((config.every_k - 1) * config.slow_chunk_length), every_k_(config.every_k) {}
  void StartEpisode() override { fast_since_slow_ = -1; }
  SwitchOutput Decide(const SwitchInput&) override {
    if (fast_since_slow_ < 0 || fast_since_slow_ >= fast_decisions_per_cycle_) {
      fast_since_slow_ = 0;
      return {kSystemSlow, {}, {}};
    }
    ++fast_since_slow_;
    return {kSystemFast, {}, {}};
  }
  std::string algorithm() const override { return "every-" + std::to_string(every_k_); }

 private:
  int fast_decisions_per_cycle_;
  int every_k_;
  int fast_since_slow_ = -1;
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
      {"dqn", "enhanced DQN (learning/rl): a trained model folder, or learning online into train_dir",
       MakeDqnSwitcher},
      {"iql", "offline IQL (learning/rl): a trained model folder", MakeIqlSwitcher},
  };
  return kinds;
}

std::unique_ptr<Switcher> MakeSwitcher(const SwitcherConfig& config) {
  return FindKind(SwitcherKinds(), config.kind, "switcher").make(config);
}

}  // namespace ems::learning
