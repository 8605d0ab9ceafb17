#include <stdexcept>

#include "learning/expert_policy.h"
#include "learning/policy.h"
#include "learning/registry.h"
#include "learning/remote/websocket_policy.h"
#include "learning/torch/torch_policy.h"

namespace ems::learning {

const std::vector<PolicyKind>& PolicyKinds() {
  static const std::vector<PolicyKind> kinds = {
      {"expert", "rule-based planner over privileged sim state (Stage I demonstrations, rig tests)",
       [](const PolicyConfig& config) { return std::make_unique<ExpertChunkPolicy>(config); }},
      {"expert-resync",
       "the DAgger relabelling teacher in closed loop: the expert re-deriving its phase from the world at every "
       "inference (`ems dataset relabel --teacher expert`)",
       [](const PolicyConfig& config) {
         PolicyConfig resync = config;
         resync.resync_every_inference = true;
         return std::make_unique<ExpertChunkPolicy>(resync);
       }},
      {"ems-model", "the project's own LibTorch model (System 2 transformer or System 1 CNN) from a model folder",
       [](const PolicyConfig& config) { return MakeTorchPolicy(config); }},
      {"torchscript", "a TorchScript module exported from PyTorch, with a manifest (docs/policy_contract.md)",
       [](const PolicyConfig& config) { return MakeTorchPolicy(config); }},
      {"websocket",
       "a policy served over openpi's websocket protocol (openpi's server, or ems serve), docs/remote_policies.md",
       [](const PolicyConfig& config) { return std::make_unique<WebsocketPolicy>(config); }},
  };
  return kinds;
}

std::unique_ptr<Policy> MakePolicy(const PolicyConfig& config) {
  return FindKind(PolicyKinds(), config.kind, "policy").make(config);
}

}  // namespace ems::learning
