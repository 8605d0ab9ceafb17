#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learning/policy.h"
#include "learning/remote/websocket_config.h"

namespace ems::learning {

// The messages of openpi's websocket policy protocol (docs/remote_policies.md), as
// msgpack bytes. NumPy arrays travel as maps {b"__ndarray__": true, b"data": raw bytes,
// b"dtype": "<f4" | "<f8" | "|u1" ..., b"shape": [...]} (openpi's msgpack_numpy); map
// keys may be str or bin on the wire and are read as either.

// Content that does not follow the protocol: not msgpack, a missing key, a wrong dtype,
// shape or size, a non-finite action. The message names what is wrong.
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A NumPy array: little-endian dtype string, shape, raw C-order bytes.
struct NdArray {
  std::string dtype;
  std::vector<int64_t> shape;
  std::string data;
};

// --- the client's side (the websocket policy kind) ---
// One observation map: every view of config.image_keys as uint8 [H, W, 3] (resized as
// config says), the state as float64 [n] in config.state_layout order, the instruction,
// and with config.rig_extras the ems/ keys. Throws std::invalid_argument when the
// observation lacks a configured view.
std::string EncodeObservationRequest(const WebsocketPolicyConfig& config, const Observation& observation,
                                     const EpisodeInfo& episode);
// The view as sent: resized to config.image_size (pad: fitted, centred, zero borders;
// stretch: both sides; none: as it is).
NdArray PrepareImage(const WebsocketPolicyConfig& config, const CameraImage& image);
// The state vector in config.state_layout order.
std::vector<double> EncodeState(const std::vector<std::string>& layout, const robot::ArmState& robot);

struct PolicyReply {
  int rows = 0;                // actions predicted (chunk)
  int columns = 0;             // action dimension
  std::vector<float> actions;  // row-major
  double infer_ms = -1;        // server_timing.infer_ms, -1 when absent
  double prev_total_ms = -1;   // server_timing.prev_total_ms (from the second call on), -1 when absent
};
// Throws ProtocolError for anything but a map with a finite 2-D float `actions` array.
PolicyReply DecodePolicyReply(const std::string& bytes);
// The metadata map sent on connect, as JSON (arrays summarised); throws ProtocolError
// unless it is a map.
nlohmann::json DecodeMetadata(const std::string& bytes);

// --- the server's side (ems serve) ---
struct DecodedRequest {
  Observation observation;
  EpisodeInfo episode;          // instruction from the prompt; the rest from ems/ keys when sent
  bool has_episode_id = false;  // ems/episode_id was sent
};
// The inverse of EncodeObservationRequest for `layout`'s keys and state layout; images
// of any size; the state as float32 or float64. Throws ProtocolError naming the key.
DecodedRequest DecodeObservationRequest(const WebsocketPolicyConfig& layout, const std::string& bytes);
// {actions: float32 [rows, dim], server_timing: {infer_ms, prev_total_ms (when >= 0)}}.
std::string EncodePolicyReply(const ActionChunk& chunk, double infer_ms, double prev_total_ms);
std::string EncodeMetadata(const nlohmann::json& metadata);

// The inverse of EncodeState (parts not in the layout keep robot's values).
void DecodeState(const std::vector<std::string>& layout, const std::vector<double>& state, robot::ArmState* robot);

}  // namespace ems::learning
