#include "analysis/run_analysis.h"

#include "analysis/failure_class.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace ems::analysis {

namespace {

std::string Bytes(int64_t bytes) {
  char text[64];
  std::snprintf(text, sizeof(text), "%lld bytes (%.2f MB)", static_cast<long long>(bytes), bytes / 1e6);
  return text;
}

}  // namespace

void AggregateGroups(RunAnalysis& run) {
  std::vector<const EpisodeMetrics*> all;
  std::map<std::string, std::vector<const EpisodeMetrics*>> tasks, suites;
  for (const EpisodeMetrics& m : run.episodes) {
    all.push_back(&m);
    tasks[m.record.task].push_back(&m);
    suites[m.suite].push_back(&m);
    run.suite_of_task[m.record.task] = m.suite;
  }
  run.overall = Aggregate(all, run.clock);
  run.by_task.clear();
  run.by_suite.clear();
  for (const auto& [task, group] : tasks) run.by_task[task] = Aggregate(group, run.clock);
  for (const auto& [suite, group] : suites) run.by_suite[suite] = Aggregate(group, run.clock);
}

namespace {

// Adds `more` into `total`: every count, bin by bin and phase by phase.
void AddTiming(SlowCallTiming& total, const SlowCallTiming& more) {
  const auto add = [](std::vector<long long>& into, const std::vector<long long>& from) {
    if (into.size() < from.size()) into.resize(from.size(), 0);
    for (size_t i = 0; i < from.size(); ++i) into[i] += from[i];
  };
  add(total.calls_by_time, more.calls_by_time);
  add(total.executed_by_time, more.executed_by_time);
  add(total.slow_executed_by_time, more.slow_executed_by_time);
  total.calls_gripper_open += more.calls_gripper_open;
  total.calls_gripper_closed += more.calls_gripper_closed;
  total.ticks_gripper_open += more.ticks_gripper_open;
  total.ticks_gripper_closed += more.ticks_gripper_closed;
  for (const auto& [phase, n] : more.calls_by_phase) total.calls_by_phase[phase] += n;
  for (const auto& [phase, n] : more.ticks_by_phase) total.ticks_by_phase[phase] += n;
}

}  // namespace

std::vector<RunAnalysis> CombineRuns(const std::vector<RunAnalysis>& runs, const std::vector<std::string>& keys) {
  if (keys.size() != runs.size()) throw std::invalid_argument("CombineRuns: one key per run");
  std::vector<RunAnalysis> systems;
  std::vector<std::string> system_keys;
  for (size_t i = 0; i < runs.size(); ++i) {
    const RunAnalysis& run = runs[i];
    const auto found = std::find(system_keys.begin(), system_keys.end(), keys[i]);
    RunAnalysis* same = nullptr;
    if (found == system_keys.end()) {
      RunAnalysis system;
      system.dir = run.dir;
      system.label = run.label;
      system.experiment = run.experiment;
      system.clock = run.clock;
      system.switcher = run.switcher;
      system.switcher_parameter = run.switcher_parameter;
      system.identity = run.identity;
      system.has_results = run.has_results;
      systems.push_back(std::move(system));
      system_keys.push_back(keys[i]);
      same = &systems.back();
    } else {
      same = &systems[found - system_keys.begin()];
      same->dir += " + " + run.dir;
    }
    ++same->combined_from;
    AddTiming(same->slow_timing, run.slow_timing);
    same->episodes.insert(same->episodes.end(), run.episodes.begin(), run.episodes.end());
    same->missing_from_log += run.missing_from_log;
    same->mismatches.insert(same->mismatches.end(), run.mismatches.begin(), run.mismatches.end());
  }
  for (RunAnalysis& system : systems) {
    AggregateGroups(system);
    std::map<std::pair<std::string, long long>, int> seen;
    for (const EpisodeMetrics& m : system.episodes) ++seen[{m.record.task, m.record.seed}];
    for (const auto& [episode, count] : seen) {
      if (count < 2) continue;
      system.notes.push_back(episode.first + " seed " + std::to_string(episode.second) + " occurs " +
                             std::to_string(count) + " times");
      ++system.sweep_problems;
    }
  }
  return systems;
}

std::vector<RunAnalysis> CombineByLabel(const std::vector<RunAnalysis>& runs) {
  std::vector<std::string> keys;
  for (const RunAnalysis& run : runs) keys.push_back(run.label + "\n" + run.clock + "\n" + run.identity);
  return CombineRuns(runs, keys);
}

bool IsSweepDir(const std::string& dir) { return std::filesystem::exists(std::filesystem::path(dir) / "sweep.json"); }

std::vector<RunAnalysis> AnalyzeSweep(const std::string& dir, std::vector<RunAnalysis>* shards,
                                      const std::function<void(const std::string&)>& on_shard) {
  const std::string path = (std::filesystem::path(dir) / "sweep.json").string();
  nlohmann::json plan;
  try {
    plan = nlohmann::json::parse(std::ifstream(path));
  } catch (const nlohmann::json::exception& error) {
    throw std::runtime_error(path + " is not a sweep plan: " + error.what());
  }
  std::map<std::string, std::string> label_of;
  for (const auto& setting : plan.at("settings")) label_of[setting.at("id")] = setting.at("label");
  std::vector<RunAnalysis> runs;
  std::vector<std::string> keys;
  std::map<std::string, std::vector<std::string>> absent;  // setting -> shards without results
  for (const auto& shard : plan.at("shards")) {
    const std::string setting = shard.at("setting"), run_dir = shard.at("run_dir");
    if (!std::filesystem::exists(std::filesystem::path(run_dir) / "results.json")) {
      absent[setting].push_back(shard.at("id"));
      continue;
    }
    if (on_shard) on_shard(run_dir);
    runs.push_back(AnalyzeRun(run_dir));
    runs.back().label = label_of.at(setting);
    keys.push_back(setting);
  }
  const std::vector<RunAnalysis> combined = CombineRuns(runs, keys);
  std::vector<std::string> order;  // CombineRuns' order: first appearance of each key
  for (const std::string& key : keys) {
    if (std::find(order.begin(), order.end(), key) == order.end()) order.push_back(key);
  }
  // One row per setting in the plan's order; a setting with no shard at all still gets
  // its (empty) row, so nothing disappears silently.
  std::vector<RunAnalysis> settings;
  for (const auto& setting : plan.at("settings")) {
    const std::string id = setting.at("id");
    const auto found = std::find(order.begin(), order.end(), id);
    RunAnalysis row;
    if (found != order.end()) {
      row = combined[found - order.begin()];
    } else {
      row.label = setting.at("label");
      row.dir = dir;
      row.clock = "lockstep";  // unknown without a run; nothing is timed
      AggregateGroups(row);    // zero counts, every failure class present
    }
    if (absent.count(id)) {
      std::string ids;
      for (const std::string& shard : absent[id]) ids += (ids.empty() ? "" : ", ") + shard;
      row.notes.push_back("shards without results.json (not run, or failed): " + ids);
      row.sweep_problems += absent[id].size();
    }
    settings.push_back(std::move(row));
  }
  if (shards != nullptr) *shards = std::move(runs);
  return settings;
}

namespace {

// config.yaml: the run's label, experiment, clock, identity (what makes two runs the
// same setting) and switcher.
void ReadRunConfig(const std::filesystem::path& config_path, RunAnalysis* run) {
  if (!std::filesystem::exists(config_path)) return;
  try {
    const YAML::Node config = YAML::LoadFile(config_path.string());
    if (config["system"]) run->label = config["system"].as<std::string>();
    if (config["experiment"]) run->experiment = config["experiment"].as<std::string>();
    if (config["clock"]) run->clock = config["clock"].as<std::string>();
    for (const char* key : {"experiment", "suite", "fusion", "while_waiting", "prefetch_ticks", "overlap"}) {
      if (config[key]) run->identity += std::string(key) + "=" + YAML::Dump(config[key]) + ";";
    }
    for (const char* section : {"slow_policy", "fast_policy", "switcher"}) {
      if (!config[section] || !config[section].IsMap()) continue;
      for (const auto& item : config[section]) {
        run->identity +=
            std::string(section) + "." + item.first.as<std::string>() + "=" + YAML::Dump(item.second) + ";";
      }
    }
    if (const YAML::Node switcher = config["switcher"]; switcher && switcher["kind"]) {
      run->switcher = switcher["kind"].as<std::string>();
      if (run->switcher == "every-k" && switcher["every_k"]) run->switcher_parameter = switcher["every_k"].as<double>();
      if (run->switcher == "random" && switcher["slow_probability"]) {
        run->switcher_parameter = switcher["slow_probability"].as<double>();
      }
    }
  } catch (const YAML::Exception& error) {
    run->notes.push_back("config.yaml not read: " + std::string(error.what()));
  }
}

// results.json: the runner's episodes (empty without the file).
std::vector<EpisodeRecord> ReadRecordedEpisodes(const std::filesystem::path& results_path, RunAnalysis* run) {
  std::vector<EpisodeRecord> recorded;
  if (!std::filesystem::exists(results_path)) {
    run->notes.push_back("no results.json: metrics come from the log alone");
    return recorded;
  }
  try {
    std::ifstream in(results_path);
    const nlohmann::json results = nlohmann::json::parse(in);
    run->clock = results.value("clock", run->clock);
    if (!results.value("system", std::string()).empty()) run->label = results["system"];
    run->experiment = results.value("experiment", run->experiment);
    for (const nlohmann::json& e : results.at("episodes")) recorded.push_back(EpisodeFromJson(e));
    run->has_results = true;
  } catch (const nlohmann::json::exception& error) {
    throw std::runtime_error("cannot read " + results_path.string() + ": " + error.what());
  }
  return recorded;
}

// Every episode of the log measured and classified; the ones cut off are listed as lost.
void MeasureLoggedEpisodes(RunAnalysis* run) {
  const auto& traces = run->log.episodes;
  std::vector<std::string> failure_errors;
  for (size_t i = 0; i < traces.size(); ++i) {
    const bool stalled = !traces[i].ended && i + 1 < traces.size();
    EpisodeMetrics m = MeasureEpisode(traces[i], run->clock, stalled);
    try {
      m.failure_class = ClassifyEpisode(traces[i], m.record.success, m.record.reason);
    } catch (const std::exception& error) {
      m.failure_class = "unknown";
      failure_errors.push_back("episode " + std::to_string(m.episode_id) + ": " + error.what());
    }
    if (m.complete)
      run->episodes.push_back(std::move(m));
    else
      run->lost_episodes.push_back(m.episode_id);
  }
  if (!failure_errors.empty()) {
    run->notes.push_back("failure class unknown for " + std::to_string(failure_errors.size()) +
                         " episode(s), first: " + failure_errors.front());
  }
}

// The log's episodes against results.json's: mismatches, and those the log cannot hold.
void CheckAgainstResults(std::vector<EpisodeRecord> recorded, RunAnalysis* run) {
  // A cut-off log cannot hold the last episodes: compare what it has.
  if (recorded.size() > run->episodes.size()) run->missing_from_log = recorded.size() - run->episodes.size();
  if (!run->log.read.summary.complete && recorded.size() > run->episodes.size()) {
    run->notes.push_back("results.json episodes " + std::to_string(run->episodes.size() + 1) + ".." +
                         std::to_string(recorded.size()) + " are not in the readable part of the log");
    recorded.resize(run->episodes.size());
  }
  run->mismatches = CompareWithResults(run->episodes, recorded, run->clock);
  static const std::set<std::string> kCounts = {"n_slow_actions", "n_fast_actions", "n_fused_actions", "slow_calls",
                                                "fast_calls"};
  std::set<int64_t> short_episodes;
  for (const Mismatch& m : run->mismatches) {
    if (kCounts.count(m.field) && std::stoll(m.logged) < std::stoll(m.recorded)) short_episodes.insert(m.episode_id);
  }
  if (!short_episodes.empty()) {
    run->notes.push_back("the log holds fewer commands or chunks than the runner counted in " +
                         std::to_string(short_episodes.size()) +
                         " episode(s): lcm-logger did not receive every datagram");
  }
}

// What reading the log skipped, filled or could not read.
void NoteLogReading(RunAnalysis* run) {
  const logger::DispatchReport& read = run->log.read;
  if (read.summary.skipped_bytes > 0) {
    run->notes.push_back("log corrupted: " + Bytes(read.summary.skipped_bytes) + " skipped in " +
                         std::to_string(read.summary.resyncs) + " stretch(es) to resynchronise on the next event, " +
                         "the first at byte offset " + std::to_string(read.summary.first_skip_offset));
  }
  if (read.summary.filled_from_mirror > 0) {
    run->notes.push_back(std::to_string(read.summary.filled_from_mirror) +
                         " event(s) of a logger's respawn gap read from the mirror log (mirror/log.lcm)");
  }
  if (!read.summary.complete) {
    run->notes.push_back("log truncated or corrupted: last complete event ends at byte offset " +
                         std::to_string(read.summary.bytes_read) + " of " + Bytes(read.summary.file_bytes) + "; " +
                         Bytes(read.summary.file_bytes - read.summary.bytes_read) + " not read; " +
                         std::to_string(run->lost_episodes.size()) + " episode(s) cut off");
  }
  for (const auto& [channel, count] : read.unknown_channels) {
    run->notes.push_back("skipped " + std::to_string(count) + " event(s) on unknown channel " + channel);
  }
  for (const auto& [channel, count] : read.undecodable) {
    run->notes.push_back("skipped " + std::to_string(count) + " undecodable event(s) on " + channel +
                         " (another message version, or corrupt)");
  }
  for (const auto& [channel, count] : read.rejected) {
    run->notes.push_back("skipped " + std::to_string(count) + " malformed message(s) on " + channel);
  }
}

// The slow calls' timing over the complete episodes.
SlowCallTiming TimeCompleteEpisodes(const RunAnalysis& run) {
  std::vector<const EpisodeTrace*> complete_traces;
  std::set<int64_t> complete_ids;
  for (const EpisodeMetrics& m : run.episodes) complete_ids.insert(m.episode_id);
  for (const EpisodeTrace& trace : run.log.episodes) {
    if (complete_ids.count(trace.episode_id)) complete_traces.push_back(&trace);
  }
  return TimeSlowCalls(complete_traces);
}

}  // namespace

RunAnalysis AnalyzeRun(const std::string& run_dir, const logger::LogDispatcher::Progress& progress) {
  namespace fs = std::filesystem;
  RunAnalysis run;
  run.dir = run_dir;
  run.label = fs::path(run_dir).lexically_normal().filename().string();
  if (run.label.empty()) run.label = fs::path(run_dir).lexically_normal().parent_path().filename().string();
  run.clock = "lockstep";
  ReadRunConfig(fs::path(run_dir) / "config.yaml", &run);
  const std::vector<EpisodeRecord> recorded = ReadRecordedEpisodes(fs::path(run_dir) / "results.json", &run);
  run.log = ReadRunLog((fs::path(run_dir) / "log.lcm").string(), progress);
  MeasureLoggedEpisodes(&run);
  if (run.has_results) CheckAgainstResults(recorded, &run);
  NoteLogReading(&run);
  AggregateGroups(run);
  run.slow_timing = TimeCompleteEpisodes(run);
  return run;
}

std::vector<std::string> SuiteColumns(const std::vector<RunAnalysis>& runs) {
  static const std::vector<std::string> kPublished = {"object", "spatial", "goal", "long"};
  std::set<std::string> present;
  for (const RunAnalysis& run : runs) {
    for (const auto& [suite, metrics] : run.by_suite) present.insert(suite);
  }
  std::vector<std::string> columns;
  for (const std::string& suite : kPublished) {
    if (present.erase(suite)) columns.push_back(suite);
  }
  columns.insert(columns.end(), present.begin(), present.end());
  return columns;
}

nlohmann::json SummaryJson(const std::vector<RunAnalysis>& runs) {
  nlohmann::json out = {{"runs", nlohmann::json::array()}};
  for (const RunAnalysis& run : runs) {
    nlohmann::json r = {{"dir", run.dir},
                        {"label", run.label},
                        {"experiment", run.experiment},
                        {"clock", run.clock},
                        {"has_results", run.has_results},
                        {"episodes", run.episodes.size()},
                        {"lost_episodes", run.lost_episodes},
                        {"missing_from_log", run.missing_from_log},
                        {"overall", ToJson(run.overall)},
                        {"slow_call_timing", ToJson(run.slow_timing)},
                        {"notes", run.notes}};
    const auto& read = run.log.read;
    r["log"] = {{"file_bytes", read.summary.file_bytes},
                {"bytes_read", read.summary.bytes_read},
                {"complete", read.summary.complete},
                {"skipped_bytes", read.summary.skipped_bytes},
                {"resyncs", read.summary.resyncs},
                {"events", read.summary.events},
                {"filled_from_mirror", read.summary.filled_from_mirror},
                {"events_per_channel", read.summary.events_per_channel},
                {"unknown_channels", read.unknown_channels},
                {"undecodable", read.undecodable},
                {"rejected", read.rejected}};
    r["by_suite"] = nlohmann::json::object();
    for (const auto& [suite, metrics] : run.by_suite) r["by_suite"][suite] = ToJson(metrics);
    r["by_task"] = nlohmann::json::object();
    for (const auto& [task, metrics] : run.by_task) {
      r["by_task"][task] = ToJson(metrics);
      r["by_task"][task]["suite"] = run.suite_of_task.at(task);
    }
    r["mismatches"] = nlohmann::json::array();
    for (const Mismatch& m : run.mismatches) {
      r["mismatches"].push_back({{"episode_id", m.episode_id},
                                 {"field", m.field},
                                 {"log", m.logged},
                                 {"results_json", m.recorded},
                                 {"wall_clock", m.timing}});
    }
    out["runs"].push_back(r);
  }
  return out;
}

void DisambiguateLabels(std::vector<RunAnalysis>& runs, const std::vector<std::string>& dirs) {
  namespace fs = std::filesystem;
  if (runs.size() != dirs.size()) throw std::invalid_argument("DisambiguateLabels: one folder per run");
  std::map<std::string, int> count;
  for (const RunAnalysis& run : runs) ++count[run.label];
  for (size_t i = 0; i < runs.size(); ++i) {
    if (count[runs[i].label] < 2) continue;
    fs::path folder = fs::path(dirs[i]).lexically_normal();
    if (folder.filename().empty()) folder = folder.parent_path();  // "run/"
    runs[i].label += " (" + folder.filename().string() + ")";
  }
}

}  // namespace ems::analysis
