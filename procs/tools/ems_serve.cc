// ems serve: any rig policy (a model folder or the expert) served over openpi's
// websocket protocol on 127.0.0.1, so openpi-protocol clients can drive the rig's
// models and the rig can use them remotely (kind websocket). docs/remote_policies.md.
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "learning/model_manifest.h"
#include "learning/policy.h"
#include "learning/remote/policy_server.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/launcher/supervisor.h"

namespace {

using namespace ems;

constexpr const char* kUsage = R"(usage: ems serve MODEL_DIR|expert [--port P] [--image-keys VIEW=KEY,...]
                 [--state-key KEY] [--state-layout PART,...] [--prompt-key KEY]
                 [--executable N] [--redundant R]

Serves the policy on ws://127.0.0.1:P (default 8000; 0 picks a free port) with
openpi's websocket protocol: on connect the metadata (the model's manifest.json and
the observation layout below); per request an observation map -> {actions,
server_timing: {infer_ms, prev_total_ms}}; GET /healthz answers 200 "OK".
Prints "ems serve: listening on 127.0.0.1:PORT" once it accepts connections.

The observation layout (the defaults are openpi's LIBERO client):
  --image-keys   agentview=observation/image,eye_in_hand=observation/wrist_image
  --state-key    observation/state     --prompt-key prompt
  --state-layout ee_pos,ee_axis_angle,fingers_signed  (parts: ee_pos, ee_axis_angle,
                 fingers, fingers_signed, joints, gripper_closed)
Images arrive as uint8 HxWx3 of any size (the model resizes them); the expert needs
the rig's privileged sim state (a client with websocket.rig_extras: true).
--executable / --redundant: the expert's chunk (default 5 + 1); a model returns its
whole predicted chunk.
)";

std::map<std::string, std::string> ParseImageKeys(const std::vector<std::string>& items) {
  std::map<std::string, std::string> keys;
  for (const std::string& item : items) {
    const size_t equals = item.find('=');
    if (equals == std::string::npos || equals == 0 || equals + 1 == item.size()) {
      throw std::invalid_argument("--image-keys expects VIEW=KEY items, got '" + item + "'");
    }
    keys[item.substr(0, equals)] = item.substr(equals + 1);
  }
  return keys;
}

}  // namespace

int main(int argc, char** argv) {
  // The rig's environment (one OpenBLAS thread above all), read by the libraries as they
  // load, so set before they do: without it the served model sums in another order and
  // its actions differ from the in-process policy's in the 7th digit.
  if (launcher::SetRigEnvironment()) {
    execv("/proc/self/exe", argv);
    std::perror("ems serve: re-exec with the rig's environment");
    return 2;
  }
  return ems::procs::RunMain("ems serve", [&] {
    procs::Flags flags(argc, argv, kUsage,
                       {"port", "image-keys", "state-key", "state-layout", "prompt-key", "executable", "redundant"},
                       {});
    if (flags.positional().size() != 1) throw std::invalid_argument("expected one MODEL_DIR or 'expert'");
    const std::string source = flags.positional().front();
    learning::PolicyServerConfig server;
    server.port = flags.GetInt("port", 8000);
    if (server.port < 0 || server.port > 65535) throw std::invalid_argument("--port must be 0..65535");
    learning::WebsocketPolicyConfig& layout = server.layout;
    if (flags.Has("image-keys")) layout.image_keys = ParseImageKeys(flags.GetList("image-keys", {}));
    layout.state_key = flags.Get("state-key", layout.state_key);
    layout.prompt_key = flags.Get("prompt-key", layout.prompt_key);
    layout.state_layout = flags.GetList("state-layout", layout.state_layout);
    learning::ValidateWebsocketConfig(layout);

    learning::PolicyConfig policy;
    policy.executable_actions = flags.GetInt("executable", 5);
    policy.redundant_actions = flags.GetInt("redundant", 1);
    if (source == "expert") {
      policy.kind = "expert";
      server.metadata = {{"kind", "expert"},
                         {"action_dim", 7},
                         {"chunk", policy.executable_actions + policy.redundant_actions},
                         {"executable", policy.executable_actions}};
    } else {
      const learning::ModelManifest manifest = learning::ReadManifest(source);  // checks the folder
      if (manifest.action_dim != 7) {  // the protocol's observation carries one arm's state
        throw std::invalid_argument(source + " acts for " + std::to_string(manifest.action_dim / 7) +
                                    " arms; ems serve serves one-arm models");
      }
      policy.kind = manifest.kind;
      policy.model_path = source;
      policy.executable_actions = 0;  // the manifest's
      std::ifstream file(source + "/manifest.json");
      server.metadata = nlohmann::json::parse(file);
    }
    auto hosted = learning::MakePolicy(policy);
    server.metadata["ems/serve"] = {{"description", hosted->description()},
                                    {"observation", learning::WebsocketConfigToJson(layout)}};
    // The client's own settings (url, timeouts, image size) mean nothing here.
    for (const char* key : {"url", "image_size", "resize", "request_timeout_s", "connect_timeout_s",
                            "reconnect_initial_s", "reconnect_max_s", "rig_extras"}) {
      server.metadata["ems/serve"]["observation"].erase(key);
    }
    std::fprintf(stderr, "ems serve: %s\n", hosted->description().c_str());
    learning::RunPolicyServer(std::move(hosted), server, [](int port) {
      std::printf("ems serve: listening on 127.0.0.1:%d\n", port);
      std::fflush(stdout);
    });
    return 0;
  });
}
