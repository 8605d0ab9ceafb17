#pragma once

#include <memory>

#include "learning/switcher.h"

namespace ems::learning {

// The learned switcher kinds of the registry (learning/rl):
//   dqn: a trained enhanced-DQN model folder (config.model_dir), greedy, noise off; with
//        config.train_dir instead it learns online as it acts (NoisyNet exploration,
//        transitions at boundaries, rewards from episode outcomes).
//   iql: a trained IQL model folder, argmax of the AWR policy.
// Both publish Q-values per system and the normalised state they decided on. A missing
// or mismatched model folder is a std::invalid_argument naming it.
std::unique_ptr<Switcher> MakeDqnSwitcher(const SwitcherConfig& config);
std::unique_ptr<Switcher> MakeIqlSwitcher(const SwitcherConfig& config);

}  // namespace ems::learning
