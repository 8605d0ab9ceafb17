#include "learning/model_manifest.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "learning/observation_features.h"

namespace ems::learning {

void WriteManifest(const ModelManifest& m, const std::string& path) {
  nlohmann::json json = {{"kind", m.kind},
                         {"system", m.system},
                         {"weights", m.weights},
                         {"views", m.views},
                         {"image_size", m.image_size},
                         {"proprio", m.proprio},
                         {"proprio_mean", m.proprio_mean},
                         {"proprio_std", m.proprio_std},
                         {"vocabulary", m.vocabulary},
                         {"max_tokens", m.max_tokens},
                         {"chunk", m.chunk},
                         {"executable", m.executable},
                         {"action_dim", m.action_dim},
                         {"model_config", m.model_config}};
  if (m.temporal_ensemble_decay >= 0) json["temporal_ensemble_decay"] = m.temporal_ensemble_decay;
  if (m.action_lead != 0) json["action_lead"] = m.action_lead;
  if (m.queued_inputs != 0) json["queued_inputs"] = m.queued_inputs;
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << json.dump(2) << '\n';
}

ModelManifest ReadManifest(const std::string& model_dir) {
  const std::string path = model_dir + "/manifest.json";
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("model manifest " + path + " is missing");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& error) {
    throw std::invalid_argument("model manifest " + path + " is not JSON: " + error.what());
  }
  ModelManifest m;
  auto field = [&](const char* name) -> const nlohmann::json& {
    if (!j.contains(name)) throw std::invalid_argument(path + ": field '" + name + "' is missing");
    return j.at(name);
  };
  try {
    m.kind = field("kind");
    m.system = j.value("system", std::string());
    m.weights = field("weights");
    m.views = field("views").get<std::vector<std::string>>();
    m.image_size = field("image_size");
    m.proprio_mean = j.value("proprio_mean", std::vector<float>());
    m.proprio_std = j.value("proprio_std", std::vector<float>());
    m.vocabulary = field("vocabulary").get<std::vector<std::string>>();
    m.max_tokens = field("max_tokens");
    m.chunk = field("chunk");
    m.executable = field("executable");
    m.action_dim = field("action_dim");
    m.model_config = j.value("model_config", nlohmann::json::object());
    m.temporal_ensemble_decay = j.value("temporal_ensemble_decay", -1.0);
    m.action_lead = j.value("action_lead", 0);
    m.queued_inputs = j.value("queued_inputs", 0);
  } catch (const nlohmann::json::exception& error) {
    throw std::invalid_argument(path + ": " + error.what());
  }
  if (m.image_size < 16 || m.image_size > 512) {
    throw std::invalid_argument(path + ": image_size is " + std::to_string(m.image_size) + ", expected 16..512 px");
  }
  for (size_t i = 0; i < m.proprio_std.size(); ++i) {
    if (!std::isfinite(m.proprio_std[i]) || m.proprio_std[i] <= 0) {
      throw std::invalid_argument(path + ": proprio_std[" + std::to_string(i) + "] is " +
                                  std::to_string(m.proprio_std[i]) + ", expected a finite value > 0");
    }
  }
  for (size_t i = 0; i < m.proprio_mean.size(); ++i) {
    if (!std::isfinite(m.proprio_mean[i])) {
      throw std::invalid_argument(path + ": proprio_mean[" + std::to_string(i) + "] is not finite");
    }
  }
  if (m.action_dim != 7 && m.action_dim != 14) {
    throw std::invalid_argument(path + ": action_dim is " + std::to_string(m.action_dim) +
                                ", an arm takes 7 (two arms 14)");
  }
  if (m.kind == "ems-model" && !m.proprio_mean.empty() &&
      m.proprio_mean.size() != static_cast<size_t>(kProprioDim + 7 * m.queued_inputs) * (m.action_dim / 7)) {
    throw std::invalid_argument(path + ": " + std::to_string(m.proprio_mean.size()) +
                                " proprio_mean entries for action_dim " + std::to_string(m.action_dim) + " (" +
                                std::to_string(kProprioDim) + " per arm, and 7 per arm for each of its " +
                                std::to_string(m.queued_inputs) + " queued_inputs)");
  }
  if (m.executable < 1 || m.executable > m.chunk)
    throw std::invalid_argument(path + ": executable must be in 1..chunk");
  if (m.action_lead < 0 || m.action_lead > kMaxActionLead) {
    throw std::invalid_argument(path + ": action_lead is " + std::to_string(m.action_lead) + ", expected 0.." +
                                std::to_string(kMaxActionLead) + " ticks");
  }
  if (m.queued_inputs < 0 || m.queued_inputs > m.action_lead) {
    throw std::invalid_argument(path + ": queued_inputs is " + std::to_string(m.queued_inputs) + ", expected 0..action_lead (" +
                                std::to_string(m.action_lead) + ")");
  }
  if (m.kind == "ems-model" && m.system != "s1" && m.system != "s2") {
    throw std::invalid_argument(path + ": system must be s1 or s2, got '" + m.system + "'");
  }
  if (m.kind != "ems-model" && m.kind != "torchscript")
    throw std::invalid_argument(path + ": unknown kind '" + m.kind + "'");
  if (!m.proprio_mean.empty() && (m.proprio_mean.size() != m.proprio_std.size())) {
    throw std::invalid_argument(path + ": proprio_mean and proprio_std differ in length");
  }
  if (!std::filesystem::exists(model_dir + "/" + m.weights)) {
    throw std::invalid_argument("model weights " + model_dir + "/" + m.weights + " are missing");
  }
  return m;
}

std::string FileHash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  uint64_t hash = 1469598103934665603ULL;
  std::vector<char> buffer(1 << 20);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      hash ^= static_cast<uint8_t>(buffer[i]);
      hash *= 1099511628211ULL;
    }
  }
  char text[17];
  std::snprintf(text, sizeof(text), "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

}  // namespace ems::learning
