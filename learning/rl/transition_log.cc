#include "learning/rl/transition_log.h"

#include <algorithm>
#include <filesystem>
#include <H5Cpp.h>

#include <map>
#include <set>
#include <stdexcept>

#include "lcmtypes/channels.h"
#include "lcmtypes/convert.h"
#include "lcmtypes/wire_check.h"
#include "ems/arm_command_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "learning/rl/switcher_state.h"
#include "logger/lcm_log_reader.h"

namespace ems::learning::rl {

namespace {

constexpr const char* kTransitionsFormat = "ems-switcher-transitions-1";

struct LoggedEpisode {
  std::string task;
  int64_t seed = 0;
  int max_steps = 0;
  int task_index = -1;
  bool ended = false;
  episode_t end;
  std::map<int64_t, switch_decision_t> decisions;  // by decision id, first answer
  std::map<int, robot_state_t> states;             // by tick, first message
  std::set<int> idle_ticks;                        // ticks commanded SOURCE_WAIT
};

template <typename Message>
bool Decode(const lcm::LogEvent& event, Message& message) {
  return lcmtypes::WireLengthsFit(Message::getTypeName(), static_cast<const uint8_t*>(event.data),
                                  static_cast<size_t>(std::max<int32_t>(0, event.datalen))) &&
         message.decode(event.data, 0, event.datalen) >= 0;
}

// One log event into the episodes it tells of; false when it does not decode.
bool TakeEvent(const lcm::LogEvent& event, std::map<int64_t, LoggedEpisode>& episodes) {
  const std::string& channel = event.channel;
  if (channel == channels::kTask) {
    task_t m;
    if (!Decode(event, m)) return false;
    LoggedEpisode& e = episodes[m.episode_id];
    e.task = m.task_name;
    e.seed = m.seed;
    e.max_steps = m.max_steps;
    e.task_index = m.task_index;
  } else if (channel == channels::kEpisode) {
    episode_t m;
    if (!Decode(event, m)) return false;
    if (m.event != episode_t::EVENT_END || episodes[m.episode_id].ended) return true;
    episodes[m.episode_id].ended = true;
    episodes[m.episode_id].end = m;
  } else if (channel == channels::kSwitchDecision) {
    switch_decision_t m;
    if (!Decode(event, m)) return false;
    episodes[m.episode_id].decisions.emplace(m.decision_id, m);
  } else if (channel == channels::kArmCommand) {
    arm_command_t m;
    if (!Decode(event, m)) return false;
    if (m.source == arm_command_t::SOURCE_WAIT) episodes[m.episode_id].idle_ticks.insert(m.tick);
  } else if (channel == channels::kRobotState) {
    robot_state_t m;
    if (!Decode(event, m)) return false;
    episodes[m.episode_id].states.emplace(m.tick, m);
  }
  return true;
}

// Why an episode gives no transitions at all, or "" when it may.
std::string Unusable(const LoggedEpisode& e) {
  if (!e.ended) return "no EPISODE END in the log";
  if (e.end.reason == "fault") return "ended as a fault";
  if (e.decisions.empty() || e.states.empty()) return "no decisions or robot states";
  return "";
}

// The episode's decisions as transitions, with the rewards of its outcome. Throws
// std::invalid_argument naming what is missing (a boundary tick without its state).
TransitionEpisode EpisodeFromLog(const LoggedEpisode& e, int64_t id, const std::string& run_label,
                                 const RewardConfig& reward, const SwitcherStateLayout& layout) {
  const StateNormalization normalization = layout.DefaultNormalization();
  // Decisions in tick order; a second decision at a tick already decided is a re-send.
  std::map<int, const switch_decision_t*> by_tick;
  for (const auto& [decision_id, decision] : e.decisions) by_tick.emplace(decision.tick, &decision);
  std::vector<DecisionRecord> records;
  SwitcherHistory history;
  for (const auto& [tick, decision] : by_tick) {
    const auto state = e.states.find(tick);
    if (state == e.states.end()) throw std::invalid_argument("no ROBOT_STATE at boundary tick " + std::to_string(tick));
    const int action = decision->system == switch_decision_t::SYSTEM_SLOW ? 1 : 0;
    const SwitcherContext context = history.Context(tick, e.max_steps, decision->previous_system, e.task_index);
    records.push_back({layout.Normalized(ArmsOf(state->second), context, normalization), action, tick});
    history.Record(action, tick);
  }
  const robot_state_t& last = e.states.rbegin()->second;
  const int8_t last_system = static_cast<int8_t>(records.back().action);
  const SwitcherContext context = history.Context(e.end.steps, e.max_steps, last_system, e.task_index);
  EpisodeOutcome outcome{e.end.steps, static_cast<bool>(e.end.success), e.end.reason,
                         layout.Normalized(ArmsOf(last), context, normalization),
                         std::vector<int>(e.idle_ticks.begin(), e.idle_ticks.end())};
  TransitionEpisode episode;
  episode.run = run_label;
  episode.episode_id = id;
  episode.task = e.task;
  episode.seed = e.seed;
  episode.success = e.end.success;
  episode.reason = e.end.reason;
  episode.steps = e.end.steps;
  episode.transitions = EpisodeTransitions(records, outcome, reward);
  for (size_t k = 0; k < episode.transitions.size(); ++k) episode.ticks.push_back(records[k].tick);
  return episode;
}

}  // namespace

LogTransitions ReadLogTransitions(const std::string& log_path, const std::string& run_label, const RewardConfig& reward,
                                  const SwitcherStateLayout& layout) {
  logger::LcmLogReader reader(log_path);
  std::map<int64_t, LoggedEpisode> episodes;
  int64_t undecodable = 0;
  while (const lcm::LogEvent* event = reader.Next()) undecodable += !TakeEvent(*event, episodes);
  LogTransitions out;
  if (undecodable > 0) out.skipped.push_back(std::to_string(undecodable) + " undecodable messages");
  for (const auto& [id, e] : episodes) {
    if (id <= 0) continue;
    const std::string label = "episode " + std::to_string(id);
    const std::string unusable = Unusable(e);
    if (!unusable.empty()) {
      out.skipped.push_back(label + ": " + unusable);
      continue;
    }
    try {
      out.episodes.push_back(EpisodeFromLog(e, id, run_label, reward, layout));
    } catch (const std::invalid_argument& error) {
      out.skipped.push_back(label + ": " + error.what());
    }
  }
  return out;
}

namespace {

void StringAttribute(H5::H5Object& object, const std::string& name, const std::string& value) {
  const H5::StrType type(H5::PredType::C_S1, std::max<size_t>(1, value.size()));
  object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
}

std::string ReadStringAttribute(const H5::H5Object& object, const std::string& name) {
  const H5::Attribute attribute = object.openAttribute(name);
  std::string value;
  attribute.read(attribute.getStrType(), value);
  return value;
}

template <typename T>
void WriteDataset(H5::Group& parent, const std::string& name, const H5::PredType& type, const std::vector<T>& values,
                  hsize_t rows, hsize_t cols) {
  const hsize_t dims[2] = {rows, cols};
  const H5::DataSpace space(cols == 0 ? 1 : 2, dims);
  H5::DataSet set = parent.createDataSet(name, type, space);
  if (rows > 0) set.write(values.data(), type);
}

template <typename T>
std::vector<T> ReadDataset(const H5::H5File& file, const std::string& path, const std::string& name,
                           const H5::PredType& type, hsize_t rows, hsize_t cols) {
  if (!file.nameExists(name)) throw std::runtime_error(path + ": no dataset '" + name + "'");
  const H5::DataSet set = file.openDataSet(name);
  const H5::DataSpace space = set.getSpace();
  hsize_t dims[2] = {0, 0};
  const int rank = space.getSimpleExtentDims(dims);
  if (dims[0] != rows || (cols == 0 ? rank != 1 : (rank != 2 || dims[1] != cols))) {
    throw std::runtime_error(path + ": dataset '" + name + "' has the wrong shape");
  }
  std::vector<T> values(rows * std::max<hsize_t>(1, cols));
  if (rows > 0) set.read(values.data(), type);
  return values;
}

}  // namespace

void WriteD4rlHdf5(const std::string& path, const std::vector<TransitionEpisode>& episodes, const RewardConfig& reward,
                   const SwitcherStateLayout& layout) {
  const int dim = layout.dim();
  std::vector<float> observations, next_observations, rewards;
  std::vector<int32_t> actions, steps, ticks, episode_index;
  std::vector<uint8_t> terminals, timeouts;
  nlohmann::json episode_info = nlohmann::json::array();
  for (size_t e = 0; e < episodes.size(); ++e) {
    const TransitionEpisode& episode = episodes[e];
    episode_info.push_back({{"run", episode.run},
                            {"episode_id", episode.episode_id},
                            {"task", episode.task},
                            {"seed", episode.seed},
                            {"success", episode.success},
                            {"reason", episode.reason},
                            {"steps", episode.steps}});
    for (size_t k = 0; k < episode.transitions.size(); ++k) {
      const Transition& t = episode.transitions[k];
      if (t.state.size() != dim || t.next_state.size() != dim) {
        throw std::invalid_argument("transitions of " + std::to_string(t.state.size()) + " features for a layout of " +
                                    std::to_string(dim));
      }
      for (int i = 0; i < dim; ++i) {
        observations.push_back(static_cast<float>(t.state[i]));
        next_observations.push_back(static_cast<float>(t.next_state[i]));
      }
      actions.push_back(t.action);
      rewards.push_back(static_cast<float>(t.reward));
      const bool timeout = t.done && episode.reason == "timeout";
      terminals.push_back(t.done && !timeout ? 1 : 0);
      timeouts.push_back(timeout ? 1 : 0);
      steps.push_back(t.steps);
      ticks.push_back(episode.ticks[k]);
      episode_index.push_back(static_cast<int32_t>(e));
    }
  }
  const hsize_t n = actions.size(), d = static_cast<hsize_t>(dim);
  const StateNormalization normalization = layout.DefaultNormalization();
  try {
    H5::Exception::dontPrint();
    // The attributes hold JSON texts that grow with the episodes (about 100 bytes each):
    // past 64 KiB an attribute needs dense storage (HDF5 1.8 file format), so the root
    // group keeps all of its attributes dense.
    H5::FileCreatPropList creation;
    H5Pset_attr_phase_change(creation.getId(), 0, 0);
    H5::FileAccPropList access;
    H5Pset_libver_bounds(access.getId(), H5F_LIBVER_V18, H5F_LIBVER_LATEST);
    H5::H5File file(path, H5F_ACC_TRUNC, creation, access);
    WriteDataset(file, "observations", H5::PredType::NATIVE_FLOAT, observations, n, d);
    WriteDataset(file, "actions", H5::PredType::NATIVE_INT32, actions, n, 0);
    WriteDataset(file, "rewards", H5::PredType::NATIVE_FLOAT, rewards, n, 0);
    WriteDataset(file, "next_observations", H5::PredType::NATIVE_FLOAT, next_observations, n, d);
    WriteDataset(file, "terminals", H5::PredType::NATIVE_UINT8, terminals, n, 0);
    WriteDataset(file, "timeouts", H5::PredType::NATIVE_UINT8, timeouts, n, 0);
    H5::Group infos = file.createGroup("infos");
    WriteDataset(infos, "steps", H5::PredType::NATIVE_INT32, steps, n, 0);
    WriteDataset(infos, "ticks", H5::PredType::NATIVE_INT32, ticks, n, 0);
    WriteDataset(infos, "episode", H5::PredType::NATIVE_INT32, episode_index, n, 0);
    StringAttribute(file, "format", kTransitionsFormat);
    StringAttribute(file, "feature_names", nlohmann::json(layout.names()).dump());
    StringAttribute(file, "state_normalization", ToJson(normalization).dump());
    StringAttribute(file, "reward", ToJson(reward).dump());
    StringAttribute(file, "episodes", episode_info.dump());
  } catch (const H5::Exception& error) {
    throw std::runtime_error("cannot write " + path + ": " + error.getDetailMsg());
  }
}

D4rlData ReadD4rlHdf5(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    throw std::runtime_error("transitions file " + path +
                             (std::filesystem::exists(path) ? " is not a file" : " does not exist"));
  }
  D4rlData data;
  try {
    H5::Exception::dontPrint();
    H5::H5File file(path, H5F_ACC_RDONLY);
    if (ReadStringAttribute(file, "format") != kTransitionsFormat) {
      throw std::runtime_error(path + ": not an " + std::string(kTransitionsFormat) + " file");
    }
    try {
      data.layout = SwitcherStateLayout::FromFeatureNames(
          nlohmann::json::parse(ReadStringAttribute(file, "feature_names")).get<std::vector<std::string>>());
    } catch (const std::exception& error) {
      throw std::runtime_error(path + ": its feature_names are not a switcher state of this build: " + error.what());
    }
    try {
      data.normalization = StateNormalizationFromJson(
          nlohmann::json::parse(ReadStringAttribute(file, "state_normalization")), data.layout.dim());
    } catch (const std::invalid_argument& error) {
      throw std::runtime_error(path + ": its state_normalization does not fit its features: " + error.what());
    }
    const H5::DataSet actions_set = file.openDataSet("actions");
    hsize_t n = 0;
    actions_set.getSpace().getSimpleExtentDims(&n);
    const hsize_t d = static_cast<hsize_t>(data.layout.dim());
    const auto observations = ReadDataset<float>(file, path, "observations", H5::PredType::NATIVE_FLOAT, n, d);
    const auto next = ReadDataset<float>(file, path, "next_observations", H5::PredType::NATIVE_FLOAT, n, d);
    const auto actions = ReadDataset<int32_t>(file, path, "actions", H5::PredType::NATIVE_INT32, n, 0);
    const auto rewards = ReadDataset<float>(file, path, "rewards", H5::PredType::NATIVE_FLOAT, n, 0);
    const auto terminals = ReadDataset<uint8_t>(file, path, "terminals", H5::PredType::NATIVE_UINT8, n, 0);
    const auto timeouts = ReadDataset<uint8_t>(file, path, "timeouts", H5::PredType::NATIVE_UINT8, n, 0);
    const auto steps = ReadDataset<int32_t>(file, path, "infos/steps", H5::PredType::NATIVE_INT32, n, 0);
    for (hsize_t i = 0; i < n; ++i) {
      Transition t;
      t.state = Eigen::Map<const Eigen::VectorXf>(observations.data() + i * d, d).cast<double>();
      t.next_state = Eigen::Map<const Eigen::VectorXf>(next.data() + i * d, d).cast<double>();
      t.action = actions[i];
      t.reward = rewards[i];
      t.done = terminals[i] || timeouts[i];
      t.steps = steps[i];
      if (t.action < 0 || t.action > 1 || t.steps < 1) {
        throw std::runtime_error(path + ": row " + std::to_string(i) + " has action " + std::to_string(t.action) +
                                 " and steps " + std::to_string(t.steps) + " (expected 0/1 and >= 1)");
      }
      data.transitions.push_back(std::move(t));
    }
    data.episodes = nlohmann::json::parse(ReadStringAttribute(file, "episodes"));
    data.reward = nlohmann::json::parse(ReadStringAttribute(file, "reward"));
  } catch (const H5::Exception& error) {
    throw std::runtime_error("cannot read " + path + ": " + error.getDetailMsg());
  }
  return data;
}

}  // namespace ems::learning::rl
