#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/rl/dqn.h"
#include "learning/rl/iql.h"
#include "learning/rl/reward.h"
#include "learning/rl/switcher_state.h"

namespace ems::learning::rl {

// A trained switcher's folder:
//   manifest.json   {"format": "ems-switcher-1", "algorithm": "dqn"|"iql",
//                    "actions": ["fast", "slow"], "state": {"features": [...],
//                    "offset": [...], "scale": [...]}, "config": {...algorithm config},
//                    "reward": {...}, "weights": "weights.json"}
//   weights.json    the networks: every layer as {"inputs", "outputs", "noisy",
//                    "weight_mu", "bias_mu"[, "weight_sigma", "bias_sigma"]}, each
//                    matrix {"rows", "cols", "values" (row-major)}; dqn: {"q"},
//                    iql: {"q1", "q2", "value", "policy"}
//   provenance.json command, revision, data hash, seed, wall time, metrics
constexpr const char* kSwitcherModelFormat = "ems-switcher-1";

struct SwitcherManifest {
  std::string algorithm;  // dqn | iql
  std::vector<std::string> features = SwitcherStateNames();
  StateNormalization normalization = DefaultStateNormalization();
  nlohmann::json config;  // ToJson(DqnConfig) or ToJson(IqlConfig)
  RewardConfig reward;
  std::string weights = "weights.json";
  // Calibrated after training (experiments/pipeline/select_switcher.py): added to the
  // slow score before the argmax, as switcher: {slow_bias} is (the two add up).
  // Optional in manifest.json ("slow_bias"), 0 when absent.
  double slow_bias = 0.0;
  SwitcherStateLayout layout() const { return SwitcherStateLayout::FromFeatureNames(features); }
};

// Writes manifest.json and the weights file into `dir` (created if missing).
void WriteSwitcherModel(const std::string& dir, const SwitcherManifest& manifest, const nlohmann::json& weights);
// Reads and checks manifest.json: missing files, another format or algorithm, a feature
// list that is not a layout of this build (SwitcherStateLayout::FromFeatureNames) are
// std::invalid_argument errors naming the file and field.
SwitcherManifest ReadSwitcherManifest(const std::string& dir, const std::string& expected_algorithm);

// A loaded model, deciding on normalised states (evaluation: no noise, no exploration).
// slow_bias, and the manifest's own, is added to the slow action's score (DQN: its Q;
// IQL: its policy logit, or its Q with greedy-q extraction) before the argmax: > 0
// calls System 2 more often, < 0 less, 0 is the model as trained. A knob on the slow
// share at deployment.
class SwitcherModel {
 public:
  // Throws std::invalid_argument naming the folder and what is wrong.
  SwitcherModel(const std::string& dir, const std::string& algorithm, double slow_bias = 0.0);
  int Decide(const Vector& state, Vector* q_values);
  const SwitcherManifest& manifest() const { return manifest_; }

 private:
  SwitcherManifest manifest_;
  double slow_bias_ = 0.0;
  std::unique_ptr<DqnLearner> dqn_;
  std::unique_ptr<IqlLearner> iql_;
};

nlohmann::json ReadJsonFile(const std::string& path);                  // throws std::invalid_argument naming the file
void WriteJsonFile(const std::string& path, const nlohmann::json& j);  // atomic (temporary + rename)

}  // namespace ems::learning::rl
