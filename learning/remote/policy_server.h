#pragma once

#include <functional>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "learning/policy.h"
#include "learning/remote/websocket_config.h"

namespace ems::learning {

struct PolicyServerConfig {
  int port = 8000;                                     // 0: any free port (reported to on_listening)
  WebsocketPolicyConfig layout;                        // the observation keys and state layout requests use
  nlohmann::json metadata = nlohmann::json::object();  // sent on every connect
};

// Serves one policy over openpi's websocket protocol on 127.0.0.1 only (docs/
// remote_policies.md): on connect the metadata map; per binary request an observation
// map -> {actions, server_timing: {infer_ms, prev_total_ms}}; GET /healthz -> 200 "OK".
// A request that cannot be decoded or answered (any exception, a non-finite action)
// gets a text frame with the error and a close with code 1011, as openpi's server;
// the server keeps serving. Each connection has a thread; inferences are serialised
// (one policy). The policy's episode starts when ems/episode_id changes, or without
// it when the prompt changes; the tick is ems/tick, or the call count in the episode.
// Blocks forever; throws std::runtime_error when the port cannot be bound.
void RunPolicyServer(std::unique_ptr<Policy> policy, const PolicyServerConfig& config,
                     const std::function<void(int port)>& on_listening);

}  // namespace ems::learning
