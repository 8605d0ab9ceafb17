#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ems::learning {

// What a trained model folder's provenance.json says about how it was made, the one
// schema every trainer writes (imitation in learning/torch, offline IQL, online DQN):
//   command, commands  the command line, and every one that trained it (resumed runs)
//   revision           the source revision ($EMS_REVISION, which ./ems sets; else "unknown")
//   trainer            {"kind": "s1" | "s2" | "iql" | "dqn", ...its settings}
//   data               what it learnt from: {"path", "fnv1a64", "bytes", ...} of a file,
//                      or for online training the experiment it ran (same keys) and more
//   seed, wall_s, metrics
//   initialised_from   {"model", "weights_fnv1a64"} when fine-tuned (omitted otherwise)
struct Provenance {
  std::string command;
  std::vector<std::string> commands;  // empty: just `command`
  std::string revision;
  nlohmann::json trainer = nlohmann::json::object();
  nlohmann::json data = nlohmann::json::object();
  unsigned long long seed = 0;
  double wall_s = 0;
  nlohmann::json metrics = nlohmann::json::object();
  nlohmann::json initialised_from;  // null: trained from scratch
};

nlohmann::json ToJson(const Provenance& provenance);
// Writes DIR/provenance.json (through a temporary file, so a reader never sees half of it).
void WriteProvenance(const std::string& dir, const Provenance& provenance);
// {"path", "fnv1a64", "bytes"} of a file (FileHash in model_manifest.h).
nlohmann::json FileProvenance(const std::string& path);
// The commands of DIR/provenance.json (a model a resumed run continues), then `command`:
// a resumed training's provenance lists every command that trained it. Just `command`
// when there is no earlier provenance or it cannot be read.
std::vector<std::string> CommandsSoFar(const std::string& dir, const std::string& command);
// $EMS_REVISION, or "unknown".
std::string SourceRevision();
// The command line of a trainer's main, its arguments joined by spaces.
std::string CommandLine(int argc, char** argv);

}  // namespace ems::learning
