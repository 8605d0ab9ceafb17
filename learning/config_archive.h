#pragma once

// One definition per config struct (STYLE.md, Drake's Serialize(Archive*)): a struct
// lists its fields once,
//
//   template <typename Archive>
//   void Serialize(Archive* archive) {
//     archive->Visit("gamma", &gamma);
//     archive->Visit("replay", &replay);  // a nested config struct
//   }
//
// and every archive walks that list: JSON out (ConfigToJson: manifests, provenance,
// the section a process receives as its --config file), JSON in over the defaults
// (ConfigFromJson), and the launcher's YAML reader (procs/runtime/launcher/yaml_archive.h).
// Fields may be bool, integers, floating point, std::string, std::vector and
// std::map<std::string, ...> of those, or another struct with a Serialize.

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace ems::learning {

class JsonConfigWriter;

// True for a struct with a Serialize(Archive*) member template.
template <typename T, typename = void>
struct IsConfig : std::false_type {};
template <typename T>
struct IsConfig<T, std::void_t<decltype(std::declval<T&>().Serialize(static_cast<JsonConfigWriter*>(nullptr)))>>
    : std::true_type {};

// Every field, defaults included, as one JSON object (nested structs as nested objects).
class JsonConfigWriter {
 public:
  template <typename T>
  void Visit(const char* name, T* value) {
    json_[name] = Write(*value);
  }
  nlohmann::json& json() { return json_; }

  template <typename T>
  static nlohmann::json Write(const T& value) {
    if constexpr (IsConfig<T>::value) {
      T copy = value;  // Serialize takes pointers to members
      JsonConfigWriter writer;
      writer.json_ = nlohmann::json::object();
      copy.Serialize(&writer);
      return writer.json_;
    } else {
      return WriteContainer(value);
    }
  }

 private:
  template <typename T>
  static nlohmann::json WriteContainer(const std::vector<T>& values) {
    nlohmann::json out = nlohmann::json::array();
    for (const T& value : values) out.push_back(Write(value));
    return out;
  }
  template <typename T>
  static nlohmann::json WriteContainer(const std::map<std::string, T>& values) {
    nlohmann::json out = nlohmann::json::object();
    for (const auto& [key, value] : values) out[key] = Write(value);
    return out;
  }
  template <typename T>
  static nlohmann::json WriteContainer(const T& value) {
    return nlohmann::json(value);
  }

  nlohmann::json json_ = nlohmann::json::object();
};

// Reads a JSON object into a struct that holds its defaults: a missing key keeps the
// default; an unknown key or a value of the wrong type throws std::invalid_argument
// "<what>: unknown key '<path>'" / "<what>: <path>: expected <type>, got <value>",
// where <path> is dotted (replay.alpha, hidden[1]).
class JsonConfigReader {
 public:
  JsonConfigReader(const nlohmann::json& json, std::string what, std::string prefix)
      : json_(json), what_(std::move(what)), prefix_(std::move(prefix)) {}

  template <typename T>
  void Visit(const char* name, T* value) {
    known_.insert(name);
    const auto found = json_.find(name);
    if (found != json_.end()) Read(*found, prefix_ + name, value);
  }

  // After the struct's Serialize: any key it did not visit is an error.
  void RefuseUnknownKeys() const {
    for (const auto& item : json_.items()) {
      if (!known_.count(item.key()))
        throw std::invalid_argument(what_ + ": unknown key '" + prefix_ + item.key() + "'");
    }
  }

  template <typename T>
  void Read(const nlohmann::json& json, const std::string& path, T* value) const {
    if constexpr (IsConfig<T>::value) {
      if (!json.is_object()) Refuse(path, "an object", json);
      JsonConfigReader reader(json, what_, path + ".");
      value->Serialize(&reader);
      reader.RefuseUnknownKeys();
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!json.is_boolean()) Refuse(path, "true or false", json);
      *value = json.get<bool>();
    } else if constexpr (std::is_integral_v<T>) {
      *value = ReadInteger<T>(json, path);
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!json.is_number()) Refuse(path, "a number", json);
      *value = json.get<T>();
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!json.is_string()) Refuse(path, "a string", json);
      *value = json.get<std::string>();
    } else {
      ReadContainer(json, path, value);
    }
  }

 private:
  template <typename T>
  void ReadContainer(const nlohmann::json& json, const std::string& path, std::vector<T>* values) const {
    if (!json.is_array()) Refuse(path, "a list", json);
    values->assign(json.size(), T{});
    for (size_t i = 0; i < json.size(); ++i) Read(json[i], path + "[" + std::to_string(i) + "]", &(*values)[i]);
  }
  template <typename T>
  void ReadContainer(const nlohmann::json& json, const std::string& path, std::map<std::string, T>* values) const {
    if (!json.is_object()) Refuse(path, "a mapping", json);
    values->clear();
    for (const auto& item : json.items()) Read(item.value(), path + "." + item.key(), &(*values)[item.key()]);
  }

  // Integers: JSON integers in range, or a float with an integral value (1e3).
  template <typename T>
  T ReadInteger(const nlohmann::json& json, const std::string& path) const {
    const bool integral = json.is_number_integer() || (json.is_number_float() && std::isfinite(json.get<double>()) &&
                                                       std::floor(json.get<double>()) == json.get<double>());
    if (!integral) Refuse(path, "an integer", json);
    if (json.is_number_unsigned()) {
      const auto v = json.get<uint64_t>();
      if (v > static_cast<uint64_t>(std::numeric_limits<T>::max())) Refuse(path, "a smaller integer", json);
      return static_cast<T>(v);
    }
    const long double v = json.is_number_float() ? json.get<double>() : static_cast<long double>(json.get<int64_t>());
    if (v < static_cast<long double>(std::numeric_limits<T>::lowest()) ||
        v > static_cast<long double>(std::numeric_limits<T>::max())) {
      Refuse(path, std::is_signed_v<T> ? "an integer in range" : "an integer >= 0", json);
    }
    return static_cast<T>(v);
  }

  [[noreturn]] void Refuse(const std::string& path, const std::string& expected, const nlohmann::json& got) const {
    throw std::invalid_argument(what_ + ": " + path + ": expected " + expected + ", got " + got.dump());
  }

  const nlohmann::json& json_;
  std::string what_, prefix_;
  std::set<std::string> known_;
};

template <typename T>
nlohmann::json ConfigToJson(const T& config) {
  static_assert(IsConfig<T>::value, "ConfigToJson needs a struct with Serialize(Archive*)");
  return JsonConfigWriter::Write(config);
}

// `json` over `defaults` (missing keys keep them); `what` names the config in errors.
template <typename T>
T ConfigFromJson(const nlohmann::json& json, const std::string& what, T defaults = T()) {
  static_assert(IsConfig<T>::value, "ConfigFromJson needs a struct with Serialize(Archive*)");
  if (!json.is_object()) throw std::invalid_argument(what + ": expected an object, got " + json.dump());
  JsonConfigReader reader(json, what, "");
  defaults.Serialize(&reader);
  reader.RefuseUnknownKeys();
  return defaults;
}

// The names a struct's Serialize visits, in its order (for "known: ..." in messages).
class ConfigKeyLister {
 public:
  template <typename T>
  void Visit(const char* name, T*) {
    keys.push_back(name);
  }
  std::vector<std::string> keys;
};
template <typename T>
std::vector<std::string> ConfigKeys() {
  T config;
  ConfigKeyLister lister;
  config.Serialize(&lister);
  return lister.keys;
}

}  // namespace ems::learning
