#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ems::learning {

// Settings of the `websocket` policy kind: a policy served over openpi's websocket
// protocol (docs/remote_policies.md). One definition drives the experiment YAML (the
// launcher), the JSON the launcher hands ems_policy, and ems serve's observation
// layout, through Serialize. The defaults are openpi's LIBERO example client.
struct WebsocketPolicyConfig {
  std::string url = "ws://127.0.0.1:8000";  // ws://HOST:PORT[/PATH]; plain ws only (no TLS)
  // Rig view name -> observation key. Views not named here are not sent.
  std::map<std::string, std::string> image_keys = {{"agentview", "observation/image"},
                                                   {"eye_in_hand", "observation/wrist_image"}};
  std::string state_key = "observation/state";  // float64 vector in state_layout order
  std::string prompt_key = "prompt";            // the task's instruction, a string
  int image_size = 224;                         // square side of the images sent; 0: as rendered
  std::string resize = "pad";  // pad: keep aspect, zero borders (openpi's resize_with_pad); stretch; none
  // Parts of the state vector, in order (StateLayoutParts() lists them with sizes).
  std::vector<std::string> state_layout = {"ee_pos", "ee_axis_angle", "fingers_signed"};
  double request_timeout_s = 10.0;   // one call: send, server inference, reply
  double connect_timeout_s = 5.0;    // TCP connect + websocket handshake + metadata
  double reconnect_initial_s = 0.5;  // wait after a failed connect, doubling per failure in a row
  double reconnect_max_s = 10.0;     // cap of that wait
  // Also send the rig's own keys (ems/episode_id, ems/tick, ems/suite, ems/task, ems/seed,
  // ems/max_steps, ems/sim_qpos, ems/sim_qvel): what `ems serve expert` needs, and what lets
  // a served model start its episodes exactly where the rig does. openpi servers ignore them.
  bool rig_extras = false;

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("url", &url);
    archive->Visit("image_keys", &image_keys);
    archive->Visit("state_key", &state_key);
    archive->Visit("prompt_key", &prompt_key);
    archive->Visit("image_size", &image_size);
    archive->Visit("resize", &resize);
    archive->Visit("state_layout", &state_layout);
    archive->Visit("request_timeout_s", &request_timeout_s);
    archive->Visit("connect_timeout_s", &connect_timeout_s);
    archive->Visit("reconnect_initial_s", &reconnect_initial_s);
    archive->Visit("reconnect_max_s", &reconnect_max_s);
    archive->Visit("rig_extras", &rig_extras);
  }
};

// A part of the state vector: name and number of float64 entries.
struct StateLayoutPart {
  std::string name;
  int size;
  std::string meaning;
};
// ee_pos (3, m, world), ee_axis_angle (3, rad), fingers (2, m: left, right opening),
// fingers_signed (2: left, -right, as robosuite's gripper qpos in openpi's LIBERO
// state), joints (7, rad), gripper_closed (1: 0 or 1).
const std::vector<StateLayoutPart>& StateLayoutParts();
int StateSize(const std::vector<std::string>& layout);

// Throws std::invalid_argument "websocket.<key>: <problem>" for the first bad field.
void ValidateWebsocketConfig(const WebsocketPolicyConfig& config);

// JSON with every field; and back, where a missing field keeps its default and an
// unknown one or a value of the wrong type is an error naming "websocket.<key>".
nlohmann::json WebsocketConfigToJson(const WebsocketPolicyConfig& config);
WebsocketPolicyConfig WebsocketConfigFromJson(const nlohmann::json& json);

// ws://HOST:PORT/PATH split up; throws std::invalid_argument for anything else.
struct WebsocketUrl {
  std::string host;
  std::string port;
  std::string path = "/";
};
WebsocketUrl ParseWebsocketUrl(const std::string& url);

}  // namespace ems::learning
