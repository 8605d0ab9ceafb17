#include "learning/rl/switcher_model.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace ems::learning::rl {

nlohmann::json ReadJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read " + path);
  try {
    nlohmann::json j;
    in >> j;
    return j;
  } catch (const nlohmann::json::exception& error) {
    throw std::invalid_argument(path + ": not valid JSON: " + error.what());
  }
}

void WriteJsonFile(const std::string& path, const nlohmann::json& j) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary);
    if (!out) throw std::runtime_error("cannot write " + temporary);
    out << j.dump(1) << '\n';
    if (!out) throw std::runtime_error("write failed: " + temporary);
  }
  std::filesystem::rename(temporary, path);
}

void WriteSwitcherModel(const std::string& dir, const SwitcherManifest& m, const nlohmann::json& weights) {
  std::filesystem::create_directories(dir);
  nlohmann::json state = ToJson(m.normalization);
  state["features"] = m.features;
  WriteJsonFile(dir + "/" + m.weights, weights);
  nlohmann::json manifest = {{"format", kSwitcherModelFormat},
                             {"algorithm", m.algorithm},
                             {"actions", {"fast", "slow"}},
                             {"state", state},
                             {"config", m.config},
                             {"reward", ToJson(m.reward)},
                             {"weights", m.weights}};
  if (m.slow_bias != 0) manifest["slow_bias"] = m.slow_bias;
  WriteJsonFile(dir + "/manifest.json", manifest);
}

SwitcherManifest ReadSwitcherManifest(const std::string& dir, const std::string& expected_algorithm) {
  if (dir.empty())
    throw std::invalid_argument("switcher kind '" + expected_algorithm + "' needs a model folder (model: DIR)");
  const std::string path = dir + "/manifest.json";
  if (!std::filesystem::exists(path)) throw std::invalid_argument("switcher model: no " + path);
  const nlohmann::json j = ReadJsonFile(path);
  auto field = [&](const char* key) -> const nlohmann::json& {
    if (!j.contains(key)) throw std::invalid_argument(path + ": missing field '" + key + "'");
    return j[key];
  };
  if (field("format") != kSwitcherModelFormat) {
    throw std::invalid_argument(path + ": format " + field("format").dump() + ", expected " + kSwitcherModelFormat);
  }
  SwitcherManifest m;
  m.algorithm = field("algorithm").get<std::string>();
  if (m.algorithm != expected_algorithm) {
    throw std::invalid_argument(path + ": algorithm '" + m.algorithm + "', but the switcher kind is '" +
                                expected_algorithm + "'");
  }
  try {
    m.features = field("state").at("features").get<std::vector<std::string>>();
    m.normalization = StateNormalizationFromJson(field("state"), static_cast<int>(m.features.size()));
    m.config = field("config");
    m.reward = RewardConfigFromJson(field("reward"));
    m.weights = field("weights").get<std::string>();
    if (j.contains("slow_bias")) m.slow_bias = j["slow_bias"].get<double>();
  } catch (const nlohmann::json::exception& error) {
    throw std::invalid_argument(path + ": " + error.what());
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument(path + ": " + error.what());
  }
  try {
    SwitcherStateLayout::FromFeatureNames(m.features);
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument(
        path + ": state.features " + nlohmann::json(m.features).dump() +
        " are not a switcher state of this build (learning/rl/switcher_state.h): " + error.what());
  }
  if (!std::isfinite(m.slow_bias)) throw std::invalid_argument(path + ": slow_bias must be a finite number");
  if (!std::filesystem::exists(dir + "/" + m.weights)) {
    throw std::invalid_argument(path + ": weights file " + dir + "/" + m.weights + " is missing");
  }
  return m;
}

SwitcherModel::SwitcherModel(const std::string& dir, const std::string& algorithm, double slow_bias)
    : manifest_(ReadSwitcherManifest(dir, algorithm)), slow_bias_(manifest_.slow_bias + slow_bias) {
  if (!std::isfinite(slow_bias)) throw std::invalid_argument(dir + ": slow_bias must be a finite number");
  const std::string weights_path = dir + "/" + manifest_.weights;
  const nlohmann::json weights = ReadJsonFile(weights_path);
  try {
    if (algorithm == "dqn") {
      dqn_ = std::make_unique<DqnLearner>(manifest_.layout().dim(), DqnConfigFromJson(manifest_.config));
      dqn_->LoadWeightsJson(weights);
    } else if (algorithm == "iql") {
      iql_ = std::make_unique<IqlLearner>(manifest_.layout().dim(), IqlConfigFromJson(manifest_.config));
      iql_->LoadWeightsJson(weights);
    } else {
      throw std::invalid_argument("unknown algorithm '" + algorithm + "'");
    }
  } catch (const std::exception& error) {
    throw std::invalid_argument(weights_path + " does not match " + dir + "/manifest.json: " + error.what());
  }
}

int SwitcherModel::Decide(const Vector& state, Vector* q_values) {
  Vector q;
  Vector scores = dqn_ ? (q = dqn_->QValues(state)) : iql_->ActionScores(state, &q);
  if (q_values) *q_values = q;
  scores(1) += slow_bias_;
  int action = 0;
  scores.maxCoeff(&action);
  return action;
}

}  // namespace ems::learning::rl
