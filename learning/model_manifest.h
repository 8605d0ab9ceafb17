#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ems::learning {

constexpr int kMaxActionLead = 20;  // ticks (1 s at 20 Hz)

// The manifest that travels with every model file (manifest.json in the model folder).
struct ModelManifest {
  std::string kind = "ems-model";    // ems-model (own LibTorch) or torchscript
  std::string system;                // s2 or s1 (ems-model)
  std::string weights = "model.pt";  // file in the folder
  std::vector<std::string> views = {"agentview", "eye_in_hand"};
  int image_size = 64;                                               // the policy resizes views to this
  std::string proprio = "ee_pos(3) rotation_columns(6) fingers(2)";  // learning/observation_features.h
  std::vector<float> proprio_mean, proprio_std;
  std::vector<std::string> vocabulary;
  int max_tokens = 16;
  int chunk = 1;       // predicted actions per inference
  int executable = 1;  // of which executed
  int action_dim = 7;  // 7 per arm: one arm 7, two arms 14 (the first arm's, then the second's)
  // >= 0: the policy executes one action per tick, the temporal ensemble (decay d, as ACT)
  // of every stored chunk that covers the tick; < 0: the chunk's rows as predicted.
  double temporal_ensemble_decay = -1.0;
  // Ticks from the observation to the chunk's first action (the trainer's --target-shift):
  // a model that predicts from an observation `action_lead` ticks old, for a fuser that
  // asks for the next chunk while the queue still runs (prefetch); 0: the chunk starts at
  // the observation's tick.
  int action_lead = 0;
  // > 0: the model also reads the actions the queue will run before its chunk's first
  // (this many, 7 per arm each, after the proprio features; ems train --read-queue):
  // what the arm does during the lead, which its observation cannot show.
  int queued_inputs = 0;
  nlohmann::json model_config;  // architecture (ems-model)
};

void WriteManifest(const ModelManifest& manifest, const std::string& path);
// Reads and checks a model folder's manifest: a missing file, a missing weights file,
// a wrong action dimension or inconsistent sizes are std::invalid_argument errors
// naming the file and field.
ModelManifest ReadManifest(const std::string& model_dir);

// FNV-1a 64-bit hash of a file's bytes, as hex (dataset identity in provenance).
std::string FileHash(const std::string& path);

}  // namespace ems::learning
