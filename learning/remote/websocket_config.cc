#include "learning/remote/websocket_config.h"

#include <cmath>
#include <set>
#include <stdexcept>

#include "learning/config_archive.h"

namespace ems::learning {
namespace {

[[noreturn]] void Fail(const std::string& key, const std::string& problem) {
  throw std::invalid_argument("websocket." + key + ": " + problem);
}

}  // namespace

const std::vector<StateLayoutPart>& StateLayoutParts() {
  static const std::vector<StateLayoutPart> parts = {
      {"ee_pos", 3, "TCP position in the world frame, m"},
      {"ee_axis_angle", 3, "TCP orientation as axis-angle, rad"},
      {"fingers", 2, "finger openings left, right, m (0..0.04)"},
      {"fingers_signed", 2, "left opening, minus right opening, m (robosuite's gripper qpos, openpi LIBERO)"},
      {"joints", 7, "arm joint angles, rad"},
      {"gripper_closed", 1, "1 when the gripper is closed, else 0"},
  };
  return parts;
}

int StateSize(const std::vector<std::string>& layout) {
  int size = 0;
  for (const std::string& name : layout) {
    bool found = false;
    for (const StateLayoutPart& part : StateLayoutParts()) {
      if (part.name == name) {
        size += part.size;
        found = true;
      }
    }
    if (!found) {
      std::string known;
      for (const StateLayoutPart& part : StateLayoutParts()) known += (known.empty() ? "" : ", ") + part.name;
      Fail("state_layout", "unknown part '" + name + "' (known: " + known + ")");
    }
  }
  return size;
}

WebsocketUrl ParseWebsocketUrl(const std::string& url) {
  const std::string scheme = "ws://";
  if (url.rfind(scheme, 0) != 0) Fail("url", "expected ws://HOST:PORT[/PATH], got '" + url + "'");
  const std::string rest = url.substr(scheme.size());
  const size_t slash = rest.find('/');
  const std::string authority = rest.substr(0, slash);
  WebsocketUrl parsed;
  if (slash != std::string::npos) parsed.path = rest.substr(slash);
  const size_t colon = authority.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == authority.size()) {
    Fail("url", "expected ws://HOST:PORT[/PATH] with a port, got '" + url + "'");
  }
  parsed.host = authority.substr(0, colon);
  parsed.port = authority.substr(colon + 1);
  for (const char c : parsed.port) {
    if (c < '0' || c > '9' || parsed.port.size() > 5) Fail("url", "port '" + parsed.port + "' is not a port number");
  }
  const long port = std::stol(parsed.port);
  if (port < 1 || port > 65535) Fail("url", "port must be 1..65535, got " + parsed.port);
  return parsed;
}

void ValidateWebsocketConfig(const WebsocketPolicyConfig& config) {
  ParseWebsocketUrl(config.url);
  if (config.image_keys.empty()) Fail("image_keys", "name at least one view: {view: key}");
  std::set<std::string> keys = {config.state_key, config.prompt_key};
  if (config.state_key.empty()) Fail("state_key", "must not be empty");
  if (config.prompt_key.empty()) Fail("prompt_key", "must not be empty");
  if (keys.size() != 2) Fail("prompt_key", "must differ from state_key");
  for (const auto& [view, key] : config.image_keys) {
    if (key.empty()) Fail("image_keys." + view, "must not be empty");
    if (!keys.insert(key).second) Fail("image_keys." + view, "key '" + key + "' is used twice");
  }
  if (config.resize != "pad" && config.resize != "stretch" && config.resize != "none") {
    Fail("resize", "expected pad, stretch or none, got '" + config.resize + "'");
  }
  if (config.resize == "none" && config.image_size != 0) {
    Fail("image_size", "must be 0 (the rendered size) with resize: none");
  }
  if (config.resize != "none" && (config.image_size < 16 || config.image_size > 1024)) {
    Fail("image_size", "must be 16..1024 px, got " + std::to_string(config.image_size));
  }
  if (config.state_layout.empty()) Fail("state_layout", "name at least one part");
  StateSize(config.state_layout);
  const std::pair<const char*, double> seconds[] = {{"request_timeout_s", config.request_timeout_s},
                                                    {"connect_timeout_s", config.connect_timeout_s},
                                                    {"reconnect_initial_s", config.reconnect_initial_s},
                                                    {"reconnect_max_s", config.reconnect_max_s}};
  for (const auto& [key, value] : seconds) {
    if (!(value > 0) || !std::isfinite(value)) Fail(key, "must be a finite number of seconds > 0");
  }
  if (config.reconnect_max_s < config.reconnect_initial_s) Fail("reconnect_max_s", "must be >= reconnect_initial_s");
}

nlohmann::json WebsocketConfigToJson(const WebsocketPolicyConfig& config) { return ConfigToJson(config); }

WebsocketPolicyConfig WebsocketConfigFromJson(const nlohmann::json& json) {
  return ConfigFromJson<WebsocketPolicyConfig>(json, "websocket");
}

}  // namespace ems::learning
