#include "learning/provenance.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "learning/model_manifest.h"
#include "learning/rl/switcher_model.h"

namespace ems::learning {

nlohmann::json ToJson(const Provenance& p) {
  nlohmann::json j = {
      {"command", p.command},   {"commands", p.commands.empty() ? std::vector<std::string>{p.command} : p.commands},
      {"revision", p.revision}, {"trainer", p.trainer},
      {"data", p.data},         {"seed", p.seed},
      {"wall_s", p.wall_s},     {"metrics", p.metrics}};
  if (!p.initialised_from.is_null()) j["initialised_from"] = p.initialised_from;
  return j;
}

void WriteProvenance(const std::string& dir, const Provenance& provenance) {
  rl::WriteJsonFile(dir + "/provenance.json", ToJson(provenance));
}

nlohmann::json FileProvenance(const std::string& path) {
  return {{"path", path}, {"fnv1a64", FileHash(path)}, {"bytes", std::filesystem::file_size(path)}};
}

std::vector<std::string> CommandsSoFar(const std::string& dir, const std::string& command) {
  std::vector<std::string> commands;
  std::ifstream in(dir + "/provenance.json");
  if (in) {
    const nlohmann::json earlier = nlohmann::json::parse(in, nullptr, false);
    if (!earlier.is_discarded() && earlier.contains("commands") && earlier["commands"].is_array()) {
      for (const auto& c : earlier["commands"]) {
        if (c.is_string()) commands.push_back(c.get<std::string>());
      }
    }
  }
  commands.push_back(command);
  return commands;
}

std::string SourceRevision() {
  const char* revision = std::getenv("EMS_REVISION");
  return revision != nullptr ? revision : "unknown";
}

std::string CommandLine(int argc, char** argv) {
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  return command;
}

}  // namespace ems::learning
