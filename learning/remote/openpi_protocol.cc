#include "learning/remote/openpi_protocol.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <msgpack.hpp>
#include <opencv2/imgproc.hpp>

namespace ems::learning {
namespace {

using Packer = msgpack::packer<msgpack::sbuffer>;

// Bounds for what a peer may send: a malformed or hostile message is refused by the
// unpacker before it allocates (images of 1024 x 1024 x 3 views fit easily).
const msgpack::unpack_limit kLimits(/*array=*/1 << 20, /*map=*/4096, /*str=*/1 << 24, /*bin=*/1 << 28,
                                    /*ext=*/1 << 20, /*depth=*/32);

void PackString(Packer& packer, const std::string& text) {
  packer.pack_str(static_cast<uint32_t>(text.size()));
  packer.pack_str_body(text.data(), static_cast<uint32_t>(text.size()));
}

void PackBin(Packer& packer, const std::string& bytes) {
  packer.pack_bin(static_cast<uint32_t>(bytes.size()));
  packer.pack_bin_body(bytes.data(), static_cast<uint32_t>(bytes.size()));
}

// openpi's msgpack_numpy writes the marker keys as bytes (bin), the dtype as str.
void PackNdArray(Packer& packer, const NdArray& array) {
  packer.pack_map(4);
  PackBin(packer, "__ndarray__");
  packer.pack_true();
  PackBin(packer, "data");
  PackBin(packer, array.data);
  PackBin(packer, "dtype");
  PackString(packer, array.dtype);
  PackBin(packer, "shape");
  packer.pack_array(static_cast<uint32_t>(array.shape.size()));
  for (const int64_t dimension : array.shape) packer.pack_int64(dimension);
}

NdArray Float64Vector(const std::vector<double>& values) {
  NdArray array{"<f8", {static_cast<int64_t>(values.size())}, std::string(values.size() * sizeof(double), '\0')};
  std::memcpy(array.data.data(), values.data(), array.data.size());  // x86-64 and aarch64 are little-endian
  return array;
}

msgpack::object_handle Unpack(const std::string& bytes, const char* what) {
  try {
    std::size_t offset = 0;
    msgpack::object_handle handle = msgpack::unpack(bytes.data(), bytes.size(), offset, nullptr, nullptr, kLimits);
    if (offset != bytes.size()) {
      throw ProtocolError(std::string(what) + ": " + std::to_string(bytes.size() - offset) +
                          " bytes after the msgpack value");
    }
    return handle;
  } catch (const ProtocolError&) {
    throw;
  } catch (const std::exception& error) {
    throw ProtocolError(std::string(what) + " is not valid msgpack: " + error.what());
  }
}

bool IsText(const msgpack::object& object) {
  return object.type == msgpack::type::STR || object.type == msgpack::type::BIN;
}

std::string TextOf(const msgpack::object& object) {
  if (object.type == msgpack::type::STR) return std::string(object.via.str.ptr, object.via.str.size);
  if (object.type == msgpack::type::BIN) return std::string(object.via.bin.ptr, object.via.bin.size);
  throw ProtocolError("expected a string");
}

const msgpack::object* Find(const msgpack::object& map, const std::string& key) {
  if (map.type != msgpack::type::MAP) return nullptr;
  for (uint32_t i = 0; i < map.via.map.size; ++i) {
    const msgpack::object_kv& entry = map.via.map.ptr[i];
    if (IsText(entry.key) && TextOf(entry.key) == key) return &entry.val;
  }
  return nullptr;
}

const msgpack::object& Require(const msgpack::object& map, const std::string& key, const char* what) {
  const msgpack::object* value = Find(map, key);
  if (value == nullptr) throw ProtocolError(std::string(what) + " has no '" + key + "'");
  return *value;
}

int64_t IntegerOf(const msgpack::object& object, const std::string& key) {
  if (object.type == msgpack::type::POSITIVE_INTEGER) {
    if (object.via.u64 > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
      throw ProtocolError("'" + key + "' is out of range");
    }
    return static_cast<int64_t>(object.via.u64);
  }
  if (object.type == msgpack::type::NEGATIVE_INTEGER) return object.via.i64;
  // A NumPy scalar: {"__npgeneric__": true, "data": v, "dtype": ...}.
  if (const msgpack::object* data = Find(object, "data"); data != nullptr && Find(object, "__npgeneric__")) {
    return IntegerOf(*data, key);
  }
  throw ProtocolError("'" + key + "' is not an integer");
}

double NumberOf(const msgpack::object& object, const std::string& key) {
  if (object.type == msgpack::type::FLOAT32 || object.type == msgpack::type::FLOAT64) return object.via.f64;
  if (object.type == msgpack::type::POSITIVE_INTEGER || object.type == msgpack::type::NEGATIVE_INTEGER) {
    return static_cast<double>(IntegerOf(object, key));
  }
  if (const msgpack::object* data = Find(object, "data"); data != nullptr && Find(object, "__npgeneric__")) {
    return NumberOf(*data, key);
  }
  throw ProtocolError("'" + key + "' is not a number");
}

size_t ItemSize(const std::string& dtype) {
  if (dtype == "|u1" || dtype == "|i1" || dtype == "|b1") return 1;
  if (dtype == "<f4" || dtype == "<i4" || dtype == "<u4") return 4;
  if (dtype == "<f8" || dtype == "<i8" || dtype == "<u8") return 8;
  return 0;
}

NdArray NdArrayOf(const msgpack::object& object, const std::string& key) {
  if (object.type != msgpack::type::MAP || !Find(object, "__ndarray__")) {
    throw ProtocolError("'" + key + "' is not a NumPy array ({__ndarray__, data, dtype, shape})");
  }
  const std::string what = "array '" + key + "'";
  NdArray array;
  const msgpack::object& data = Require(object, "data", what.c_str());
  const msgpack::object& dtype = Require(object, "dtype", what.c_str());
  const msgpack::object& shape = Require(object, "shape", what.c_str());
  if (!IsText(data) || !IsText(dtype) || shape.type != msgpack::type::ARRAY) {
    throw ProtocolError(what + ": data must be bytes, dtype a string, shape a list");
  }
  array.data = TextOf(data);
  array.dtype = TextOf(dtype);
  const size_t item = ItemSize(array.dtype);
  if (item == 0) throw ProtocolError(what + ": unsupported dtype '" + array.dtype + "' (little-endian numbers only)");
  // The element count in 64 bits, refusing any dimension that could overflow it.
  uint64_t count = 1;
  for (uint32_t i = 0; i < shape.via.array.size; ++i) {
    const int64_t dimension = IntegerOf(shape.via.array.ptr[i], key + ".shape");
    if (dimension < 0 || dimension > (int64_t{1} << 31)) throw ProtocolError(what + ": bad dimension in shape");
    array.shape.push_back(dimension);
    count *= static_cast<uint64_t>(dimension);
    if (count > (uint64_t{1} << 40)) throw ProtocolError(what + ": shape too large");
  }
  if (count * item != array.data.size()) {
    throw ProtocolError(what + ": " + std::to_string(array.data.size()) + " data bytes for shape of " +
                        std::to_string(count) + " x " + std::to_string(item) + "-byte items");
  }
  return array;
}

std::vector<double> Float64sOf(const NdArray& array, const std::string& key) {
  const size_t count = array.data.size() / std::max<size_t>(1, ItemSize(array.dtype));
  std::vector<double> values(count);
  if (array.dtype == "<f8") {
    std::memcpy(values.data(), array.data.data(), array.data.size());
  } else if (array.dtype == "<f4") {
    std::vector<float> floats(count);
    std::memcpy(floats.data(), array.data.data(), array.data.size());
    for (size_t i = 0; i < count; ++i) values[i] = floats[i];
  } else {
    throw ProtocolError("'" + key + "' must be float32 or float64, got dtype '" + array.dtype + "'");
  }
  return values;
}

nlohmann::json JsonOf(const msgpack::object& object, int depth) {
  if (depth > 16) return "...";
  switch (object.type) {
    case msgpack::type::NIL:
      return nullptr;
    case msgpack::type::BOOLEAN:
      return object.via.boolean;
    case msgpack::type::POSITIVE_INTEGER:
      return object.via.u64;
    case msgpack::type::NEGATIVE_INTEGER:
      return object.via.i64;
    case msgpack::type::FLOAT32:
    case msgpack::type::FLOAT64:
      return object.via.f64;
    case msgpack::type::STR:
    case msgpack::type::BIN:
      return TextOf(object);
    case msgpack::type::ARRAY: {
      nlohmann::json list = nlohmann::json::array();
      for (uint32_t i = 0; i < object.via.array.size; ++i) list.push_back(JsonOf(object.via.array.ptr[i], depth + 1));
      return list;
    }
    case msgpack::type::MAP: {
      if (Find(object, "__ndarray__")) {
        const NdArray array = NdArrayOf(object, "metadata");
        return {{"ndarray", array.dtype}, {"shape", array.shape}};
      }
      nlohmann::json map = nlohmann::json::object();
      for (uint32_t i = 0; i < object.via.map.size; ++i) {
        const msgpack::object_kv& entry = object.via.map.ptr[i];
        map[IsText(entry.key) ? TextOf(entry.key) : JsonOf(entry.key, depth + 1).dump()] = JsonOf(entry.val, depth + 1);
      }
      return map;
    }
    default:
      return "(unsupported msgpack type)";
  }
}

void PackJson(Packer& packer, const nlohmann::json& json) {
  if (json.is_object()) {
    packer.pack_map(static_cast<uint32_t>(json.size()));
    for (const auto& item : json.items()) {
      PackString(packer, item.key());
      PackJson(packer, item.value());
    }
  } else if (json.is_array()) {
    packer.pack_array(static_cast<uint32_t>(json.size()));
    for (const nlohmann::json& item : json) PackJson(packer, item);
  } else if (json.is_string()) {
    PackString(packer, json.get<std::string>());
  } else if (json.is_boolean()) {
    json.get<bool>() ? packer.pack_true() : packer.pack_false();
  } else if (json.is_number_unsigned()) {
    packer.pack_uint64(json.get<uint64_t>());
  } else if (json.is_number_integer()) {
    packer.pack_int64(json.get<int64_t>());
  } else if (json.is_number_float()) {
    packer.pack_double(json.get<double>());
  } else {
    packer.pack_nil();
  }
}

// The rig's own keys (rig_extras), beside openpi's.
constexpr const char* kEpisodeIdKey = "ems/episode_id";
constexpr const char* kTickKey = "ems/tick";
constexpr const char* kSuiteKey = "ems/suite";
constexpr const char* kTaskKey = "ems/task";
constexpr const char* kSeedKey = "ems/seed";
constexpr const char* kMaxStepsKey = "ems/max_steps";
constexpr const char* kSimQposKey = "ems/sim_qpos";
constexpr const char* kSimQvelKey = "ems/sim_qvel";

}  // namespace

NdArray PrepareImage(const WebsocketPolicyConfig& config, const CameraImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != static_cast<size_t>(image.width) * image.height * 3) {
    throw std::invalid_argument("view '" + image.name + "' is not a " + std::to_string(image.width) + "x" +
                                std::to_string(image.height) + " RGB image");
  }
  const cv::Mat source(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat sent;
  const int side = config.image_size;
  if (config.resize == "none") {
    sent = source;
  } else {
    int width = side, height = side;
    if (config.resize == "pad") {
      // Fit the longer side, keep the aspect ratio; zero borders centre the rest.
      const double scale = std::min(static_cast<double>(side) / image.width, static_cast<double>(side) / image.height);
      width = std::max(1, static_cast<int>(std::lround(image.width * scale)));
      height = std::max(1, static_cast<int>(std::lround(image.height * scale)));
    }
    cv::Mat resized;
    // Area averaging shrinks without aliasing; bilinear (as openpi's PIL resize) enlarges.
    const int interpolation = width < image.width ? cv::INTER_AREA : cv::INTER_LINEAR;
    cv::resize(source, resized, cv::Size(width, height), 0, 0, interpolation);
    sent = cv::Mat::zeros(side, side, CV_8UC3);
    resized.copyTo(sent(cv::Rect((side - width) / 2, (side - height) / 2, width, height)));
  }
  NdArray array{"|u1", {sent.rows, sent.cols, 3}, std::string()};
  const cv::Mat contiguous = sent.isContinuous() ? sent : sent.clone();
  array.data.assign(reinterpret_cast<const char*>(contiguous.data), contiguous.total() * 3);
  return array;
}

std::vector<double> EncodeState(const std::vector<std::string>& layout, const robot::ArmState& robot) {
  std::vector<double> state;
  for (const std::string& part : layout) {
    if (part == "ee_pos") {
      state.insert(state.end(), {robot.ee_position_m.x(), robot.ee_position_m.y(), robot.ee_position_m.z()});
    } else if (part == "ee_axis_angle") {
      state.insert(state.end(),
                   {robot.ee_axis_angle_rad.x(), robot.ee_axis_angle_rad.y(), robot.ee_axis_angle_rad.z()});
    } else if (part == "fingers") {
      state.insert(state.end(), {robot.finger_left_m, robot.finger_right_m});
    } else if (part == "fingers_signed") {
      state.insert(state.end(), {robot.finger_left_m, -robot.finger_right_m});
    } else if (part == "joints") {
      for (int j = 0; j < robot.joints_rad.size(); ++j) state.push_back(robot.joints_rad[j]);
    } else if (part == "gripper_closed") {
      state.push_back(robot.gripper_closed ? 1.0 : 0.0);
    } else {
      throw std::invalid_argument("unknown state layout part '" + part + "'");
    }
  }
  return state;
}

void DecodeState(const std::vector<std::string>& layout, const std::vector<double>& state, robot::ArmState* robot) {
  size_t at = 0;
  auto next = [&]() { return state.at(at++); };
  for (const std::string& part : layout) {
    if (part == "ee_pos") {
      for (int i = 0; i < 3; ++i) robot->ee_position_m[i] = next();
    } else if (part == "ee_axis_angle") {
      for (int i = 0; i < 3; ++i) robot->ee_axis_angle_rad[i] = next();
      const double angle = robot->ee_axis_angle_rad.norm();
      robot->ee_orientation = angle > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, robot->ee_axis_angle_rad / angle))
                                        : Eigen::Quaterniond::Identity();
    } else if (part == "fingers") {
      robot->finger_left_m = next();
      robot->finger_right_m = next();
    } else if (part == "fingers_signed") {
      robot->finger_left_m = next();
      robot->finger_right_m = -next();
    } else if (part == "joints") {
      for (int j = 0; j < robot->joints_rad.size(); ++j) robot->joints_rad[j] = next();
    } else if (part == "gripper_closed") {
      robot->gripper_closed = next() > 0.5;
    }
  }
}

std::string EncodeObservationRequest(const WebsocketPolicyConfig& config, const Observation& observation,
                                     const EpisodeInfo& episode) {
  msgpack::sbuffer buffer;
  Packer packer(buffer);
  const uint32_t extras = config.rig_extras ? 8 : 0;
  packer.pack_map(static_cast<uint32_t>(config.image_keys.size()) + 2 + extras);
  for (const auto& [view, key] : config.image_keys) {
    const CameraImage* image = nullptr;
    for (const CameraImage& candidate : observation.images) {
      if (candidate.name == view) image = &candidate;
    }
    if (image == nullptr)
      throw std::invalid_argument("the observation has no view '" + view + "' (websocket.image_keys)");
    PackString(packer, key);
    PackNdArray(packer, PrepareImage(config, *image));
  }
  PackString(packer, config.state_key);
  PackNdArray(packer, Float64Vector(EncodeState(config.state_layout, observation.robot)));
  PackString(packer, config.prompt_key);
  PackString(packer, episode.instruction);
  if (config.rig_extras) {
    PackString(packer, kEpisodeIdKey);
    packer.pack_int64(observation.episode_id);
    PackString(packer, kTickKey);
    packer.pack_int64(observation.tick);
    PackString(packer, kSuiteKey);
    PackString(packer, episode.suite);
    PackString(packer, kTaskKey);
    PackString(packer, episode.task_name);
    PackString(packer, kSeedKey);
    packer.pack_uint64(episode.seed);
    PackString(packer, kMaxStepsKey);
    packer.pack_int64(episode.max_steps);
    PackString(packer, kSimQposKey);
    PackNdArray(packer, Float64Vector(observation.sim_qpos));
    PackString(packer, kSimQvelKey);
    PackNdArray(packer, Float64Vector(observation.sim_qvel));
  }
  return std::string(buffer.data(), buffer.size());
}

PolicyReply DecodePolicyReply(const std::string& bytes) {
  const msgpack::object_handle handle = Unpack(bytes, "the reply");
  const msgpack::object& reply = handle.get();
  if (reply.type != msgpack::type::MAP) throw ProtocolError("the reply is not a map");
  const NdArray actions = NdArrayOf(Require(reply, "actions", "the reply"), "actions");
  if (actions.shape.size() != 2 || actions.shape[0] < 1 || actions.shape[1] < 1) {
    throw ProtocolError("'actions' must be a 2-D array [chunk, action_dim], got " +
                        std::to_string(actions.shape.size()) + "-D");
  }
  PolicyReply parsed;
  parsed.rows = static_cast<int>(actions.shape[0]);
  parsed.columns = static_cast<int>(actions.shape[1]);
  const std::vector<double> values = Float64sOf(actions, "actions");
  parsed.actions.reserve(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      throw ProtocolError("'actions' has a non-finite value at row " + std::to_string(i / parsed.columns) +
                          ", column " + std::to_string(i % parsed.columns));
    }
    parsed.actions.push_back(static_cast<float>(values[i]));
  }
  if (const msgpack::object* timing = Find(reply, "server_timing"); timing != nullptr) {
    if (const msgpack::object* infer = Find(*timing, "infer_ms")) parsed.infer_ms = NumberOf(*infer, "infer_ms");
    if (const msgpack::object* total = Find(*timing, "prev_total_ms")) {
      parsed.prev_total_ms = NumberOf(*total, "prev_total_ms");
    }
  }
  return parsed;
}

nlohmann::json DecodeMetadata(const std::string& bytes) {
  const msgpack::object_handle handle = Unpack(bytes, "the server's metadata");
  if (handle.get().type != msgpack::type::MAP) throw ProtocolError("the server's metadata is not a map");
  return JsonOf(handle.get(), 0);
}

DecodedRequest DecodeObservationRequest(const WebsocketPolicyConfig& layout, const std::string& bytes) {
  const msgpack::object_handle handle = Unpack(bytes, "the observation");
  const msgpack::object& request = handle.get();
  if (request.type != msgpack::type::MAP) throw ProtocolError("the observation is not a map");
  DecodedRequest decoded;
  for (const auto& [view, key] : layout.image_keys) {
    const NdArray image = NdArrayOf(Require(request, key, "the observation"), key);
    if (image.dtype != "|u1" || image.shape.size() != 3 || image.shape[2] != 3 || image.shape[0] < 1 ||
        image.shape[1] < 1) {
      throw ProtocolError("'" + key + "' must be a uint8 [H, W, 3] image, got dtype " + image.dtype);
    }
    decoded.observation.images.push_back({view, static_cast<int>(image.shape[1]), static_cast<int>(image.shape[0]),
                                          std::vector<uint8_t>(image.data.begin(), image.data.end())});
  }
  const NdArray state = NdArrayOf(Require(request, layout.state_key, "the observation"), layout.state_key);
  const std::vector<double> values = Float64sOf(state, layout.state_key);
  const int expected = StateSize(layout.state_layout);
  if (state.shape.size() != 1 || static_cast<int>(values.size()) != expected) {
    throw ProtocolError("'" + layout.state_key + "' must be a vector of " + std::to_string(expected) +
                        " values (state layout of the server), got " + std::to_string(values.size()));
  }
  DecodeState(layout.state_layout, values, &decoded.observation.robot);
  const msgpack::object& prompt = Require(request, layout.prompt_key, "the observation");
  if (!IsText(prompt)) throw ProtocolError("'" + layout.prompt_key + "' must be a string");
  decoded.episode.instruction = TextOf(prompt);
  if (const msgpack::object* episode_id = Find(request, kEpisodeIdKey)) {
    decoded.has_episode_id = true;
    decoded.episode.episode_id = IntegerOf(*episode_id, kEpisodeIdKey);
    decoded.observation.episode_id = decoded.episode.episode_id;
  }
  if (const msgpack::object* tick = Find(request, kTickKey)) {
    decoded.observation.tick = static_cast<int>(IntegerOf(*tick, kTickKey));
  }
  if (const msgpack::object* suite = Find(request, kSuiteKey); suite && IsText(*suite)) {
    decoded.episode.suite = TextOf(*suite);
  }
  if (const msgpack::object* task = Find(request, kTaskKey); task && IsText(*task)) {
    decoded.episode.task_name = TextOf(*task);
  }
  if (const msgpack::object* seed = Find(request, kSeedKey)) {
    decoded.episode.seed = static_cast<uint64_t>(IntegerOf(*seed, kSeedKey));
  }
  if (const msgpack::object* steps = Find(request, kMaxStepsKey)) {
    decoded.episode.max_steps = static_cast<int>(IntegerOf(*steps, kMaxStepsKey));
  }
  if (const msgpack::object* qpos = Find(request, kSimQposKey)) {
    decoded.observation.sim_qpos = Float64sOf(NdArrayOf(*qpos, kSimQposKey), kSimQposKey);
  }
  if (const msgpack::object* qvel = Find(request, kSimQvelKey)) {
    decoded.observation.sim_qvel = Float64sOf(NdArrayOf(*qvel, kSimQvelKey), kSimQvelKey);
  }
  return decoded;
}

std::string EncodePolicyReply(const ActionChunk& chunk, double infer_ms, double prev_total_ms) {
  msgpack::sbuffer buffer;
  Packer packer(buffer);
  packer.pack_map(2);
  PackString(packer, "actions");
  NdArray actions{
      "<f4", {chunk.num_actions(), chunk.action_dim}, std::string(chunk.values.size() * sizeof(float), '\0')};
  std::memcpy(actions.data.data(), chunk.values.data(), actions.data.size());
  PackNdArray(packer, actions);
  PackString(packer, "server_timing");
  packer.pack_map(prev_total_ms >= 0 ? 2 : 1);
  PackString(packer, "infer_ms");
  packer.pack_double(infer_ms);
  if (prev_total_ms >= 0) {
    PackString(packer, "prev_total_ms");
    packer.pack_double(prev_total_ms);
  }
  return std::string(buffer.data(), buffer.size());
}

std::string EncodeMetadata(const nlohmann::json& metadata) {
  msgpack::sbuffer buffer;
  Packer packer(buffer);
  PackJson(packer, metadata);
  return std::string(buffer.data(), buffer.size());
}

}  // namespace ems::learning
