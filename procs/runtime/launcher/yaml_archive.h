#pragma once

// The experiment file's side of the config archives (learning/config_archive.h): a
// struct's Serialize written as a YAML map (the launcher's defaults come from the
// structs' own defaults) and read back from one, each value through yaml-cpp's
// conversion and a type error naming the file and the dotted key.

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "learning/config_archive.h"

namespace ems::launcher {

class YamlConfigWriter {
 public:
  template <typename T>
  void Visit(const char* name, T* value) {
    if (!leave_out_.count(name)) node_[name] = Write(*value);
  }

  // Every field of `config` but the names in `leave_out` (keys the launcher derives).
  template <typename T>
  static YAML::Node Write(const T& value, std::set<std::string> leave_out = {}) {
    if constexpr (learning::IsConfig<T>::value) {
      T copy = value;
      YamlConfigWriter writer;
      writer.leave_out_ = std::move(leave_out);
      copy.Serialize(&writer);
      return writer.node_;
    } else {
      return WriteValue(value);
    }
  }

 private:
  template <typename T>
  static YAML::Node WriteValue(const std::vector<T>& values) {
    YAML::Node out(YAML::NodeType::Sequence);
    for (const T& value : values) out.push_back(Write(value));
    return out;
  }
  template <typename T>
  static YAML::Node WriteValue(const std::map<std::string, T>& values) {
    YAML::Node out(YAML::NodeType::Map);
    for (const auto& [key, value] : values) out[key] = Write(value);
    return out;
  }
  template <typename T>
  static YAML::Node WriteValue(const T& value) {
    return YAML::Node(value);
  }

  YAML::Node node_{YAML::NodeType::Map};
  std::set<std::string> leave_out_;
};

// Reads the keys a struct visits from a YAML map that the launcher has already merged
// over its defaults (so unknown keys were refused there); a key the map lacks keeps the
// struct's value. A value of the wrong type throws std::invalid_argument
// "<path>: <key>: cannot read '<value>' as <type>".
class YamlConfigReader {
 public:
  YamlConfigReader(const YAML::Node& node, std::string path, std::string prefix)
      : node_(node), path_(std::move(path)), prefix_(std::move(prefix)) {}

  template <typename T>
  void Visit(const char* name, T* value) {
    if (node_[name]) Read(node_[name], prefix_ + name, value);
  }

  template <typename T>
  void Read(const YAML::Node& node, const std::string& key, T* value) const {
    if constexpr (learning::IsConfig<T>::value) {
      if (!node.IsMap()) Refuse(node, key, "a mapping");
      YamlConfigReader reader(node, path_, key + ".");
      value->Serialize(&reader);
    } else {
      ReadValue(node, key, value);
    }
  }

 private:
  template <typename T>
  void ReadValue(const YAML::Node& node, const std::string& key, std::vector<T>* values) const {
    if (!node.IsSequence()) Refuse(node, key, "a list");
    values->assign(node.size(), T{});
    for (size_t i = 0; i < node.size(); ++i) Read(node[i], key + "[" + std::to_string(i) + "]", &(*values)[i]);
  }
  template <typename T>
  void ReadValue(const YAML::Node& node, const std::string& key, std::map<std::string, T>* values) const {
    if (!node.IsMap()) Refuse(node, key, "a mapping");
    values->clear();
    for (const auto& item : node) {
      const std::string name = item.first.as<std::string>();
      Read(item.second, key + "." + name, &(*values)[name]);
    }
  }
  template <typename T>
  void ReadValue(const YAML::Node& node, const std::string& key, T* value) const {
    if (!node.IsScalar()) Refuse(node, key, "a single value");
    try {
      *value = node.as<T>();
    } catch (const YAML::Exception&) {
      Refuse(node, key, "the expected type");
    }
  }

  [[noreturn]] void Refuse(const YAML::Node& node, const std::string& key, const std::string& expected) const {
    throw std::invalid_argument(path_ + ": " + key + ": cannot read '" + YAML::Dump(node) + "' as " + expected);
  }

  const YAML::Node& node_;
  std::string path_, prefix_;
};

// `node` (a merged section at `key` of the file `path`) over `defaults`.
template <typename T>
T ConfigFromYaml(const YAML::Node& node, const std::string& path, const std::string& key, T defaults = T()) {
  YamlConfigReader(YAML::Node(YAML::NodeType::Map), path, "").Read(node, key, &defaults);
  return defaults;
}

// For a map the merge does not check (under processes, hosts): every key must be one
// of T's; else std::invalid_argument "<path>: <key>.<name>: unknown key (known: a, b)".
template <typename T>
void RefuseUnknownYamlKeys(const YAML::Node& node, const std::string& path, const std::string& key) {
  if (!node.IsMap()) return;
  const std::vector<std::string> known = learning::ConfigKeys<T>();
  for (const auto& item : node) {
    const std::string name = item.first.as<std::string>();
    if (std::find(known.begin(), known.end(), name) != known.end()) continue;
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    throw std::invalid_argument(path + ": " + key + "." + name + ": unknown key (known: " + list + ")");
  }
}

template <typename T>
YAML::Node ConfigToYaml(const T& config, std::set<std::string> leave_out = {}) {
  return YamlConfigWriter::Write(config, std::move(leave_out));
}

}  // namespace ems::launcher
