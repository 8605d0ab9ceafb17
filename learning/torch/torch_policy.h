#pragma once

#include <memory>
#include <string>

#include "learning/model_manifest.h"
#include "learning/policy.h"

namespace ems::learning {

// The project's own LibTorch models (kind ems-model) and TorchScript modules exported
// from PyTorch (kind torchscript) behind the policy contract. Both read a model folder
// (PolicyConfig::model_path) with manifest.json. TorchScript contract (docs):
//   forward(images: float32[1, V, 3, S, S] in [0, 1], proprio: float32[1, 11]
//           normalised with the manifest's stats, tokens: int64[1, max_tokens])
//     -> float32[1, chunk, 7] in [-1, 1]
std::unique_ptr<Policy> MakeTorchPolicy(const PolicyConfig& config);

}  // namespace ems::learning
