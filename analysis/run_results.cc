#include "analysis/run_results.h"

#include <algorithm>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include <fcntl.h>
#include <unistd.h>

namespace ems::analysis {

RunSummary Summarize(const std::vector<EpisodeRecord>& episodes, const std::string& clock) {
  if (clock != "lockstep" && clock != "realtime") throw std::invalid_argument("unknown clock '" + clock + "'");
  RunSummary summary;
  if (episodes.empty()) return summary;
  long long successes = 0, slow = 0, fast = 0, executed = 0;
  double inference_s = 0, completion_s = 0, success_completion_s = 0;
  for (const EpisodeRecord& e : episodes) {
    successes += e.success;
    slow += e.n_slow_actions;
    fast += e.n_fast_actions;
    executed += e.n_slow_actions + e.n_fast_actions + e.n_fused_actions;
    inference_s += e.inference_s_slow + e.inference_s_fast;
    completion_s += e.completion_s;
    if (e.success) success_completion_s += e.completion_s;
  }
  summary.success_rate = static_cast<double>(successes) / episodes.size();
  summary.rho_sw = fast > 0 ? static_cast<double>(slow) / fast : std::numeric_limits<double>::infinity();
  const double denominator = clock == "lockstep" ? inference_s : completion_s;
  summary.f_action_hz = denominator > 0 ? executed / denominator : 0.0;
  summary.mean_completion_s = completion_s / episodes.size();
  summary.mean_success_completion_s = successes > 0 ? success_completion_s / successes : 0.0;
  return summary;
}

void DroppedActionTally::OnChunk(int64_t decision_id, bool slow, int num_executable) {
  Decision& d = decisions_[decision_id];
  (slow ? d.slow : d.fast) = num_executable;
}

void DroppedActionTally::OnExecuted(int64_t decision_id) {
  ++decisions_[decision_id].executed;
  last_executed_ = std::max(last_executed_, decision_id);
}

long long DroppedActionTally::Count() const {
  long long dropped = 0;
  for (const auto& [id, d] : decisions_) {
    if (id >= last_executed_) break;
    const int own = d.slow >= 0 ? d.slow : d.fast;
    if (own > d.executed) dropped += own - d.executed;
  }
  return dropped;
}

nlohmann::json ToJson(const EpisodeRecord& e) {
  return {{"task", e.task},
          {"seed", e.seed},
          {"success", e.success},
          {"reason", e.reason},
          {"steps", e.steps},
          {"n_slow_actions", e.n_slow_actions},
          {"n_fast_actions", e.n_fast_actions},
          {"n_fused_actions", e.n_fused_actions},
          {"slow_calls", e.slow_calls},
          {"fast_calls", e.fast_calls},
          {"inference_s_slow", e.inference_s_slow},
          {"inference_s_fast", e.inference_s_fast},
          {"completion_s", e.completion_s},
          {"wait_s", e.wait_s},
          {"idle_ticks", e.idle_ticks},
          {"dropped_actions", e.dropped_actions}};
}

EpisodeRecord EpisodeFromJson(const nlohmann::json& j) {
  EpisodeRecord e;
  e.task = j.at("task").get<std::string>();
  e.seed = j.at("seed").get<long long>();
  e.success = j.at("success").get<bool>();
  e.reason = j.value("reason", std::string());
  e.steps = j.at("steps").get<int>();
  e.n_slow_actions = j.at("n_slow_actions").get<long long>();
  e.n_fast_actions = j.at("n_fast_actions").get<long long>();
  e.n_fused_actions = j.at("n_fused_actions").get<long long>();
  e.slow_calls = j.at("slow_calls").get<long long>();
  e.fast_calls = j.at("fast_calls").get<long long>();
  e.inference_s_slow = j.at("inference_s_slow").get<double>();
  e.inference_s_fast = j.at("inference_s_fast").get<double>();
  e.completion_s = j.at("completion_s").get<double>();
  e.wait_s = j.at("wait_s").get<double>();
  e.idle_ticks = j.value("idle_ticks", 0LL);  // runs from before modelled latency have none
  e.dropped_actions = j.value("dropped_actions", 0LL);
  return e;
}

nlohmann::json ResultsJson(const std::string& experiment, const std::string& clock, const std::string& system,
                           const std::vector<EpisodeRecord>& episodes) {
  nlohmann::json results = {{"experiment", experiment}, {"clock", clock}, {"system", system}};
  results["episodes"] = nlohmann::json::array();
  for (const EpisodeRecord& e : episodes) results["episodes"].push_back(ToJson(e));
  const RunSummary s = Summarize(episodes, clock);
  results["summary"] = {{"success_rate", s.success_rate},
                        {"rho_sw", std::isfinite(s.rho_sw) ? nlohmann::json(s.rho_sw) : nlohmann::json(nullptr)},
                        {"f_action_hz", s.f_action_hz},
                        {"mean_completion_s", s.mean_completion_s},
                        {"mean_success_completion_s", s.mean_success_completion_s}};
  return results;
}

RunnerProgress ReadRunnerProgress(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  RunnerProgress progress;
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no newline after it: cut off mid-write
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    try {
      if (first) {
        if (j.is_discarded() || !j.is_object() || !j.contains("plan") || !j.at("plan").is_array()) {
          throw std::runtime_error("its first line is not a plan");
        }
        progress.plan = j.at("plan");
      } else {
        if (j.is_discarded())
          throw std::runtime_error("line " + std::to_string(progress.episodes.size() + 2) + " is not JSON");
        progress.episodes.push_back(EpisodeFromJson(j));
      }
    } catch (const nlohmann::json::exception& e) {
      throw std::runtime_error(path + " is not a runner progress file: line " +
                               std::to_string(progress.episodes.size() + 2) + ": " + e.what());
    } catch (const std::runtime_error& e) {
      throw std::runtime_error(path + " is not a runner progress file: " + e.what());
    }
    first = false;
    progress.complete_bytes += line.size() + 1;
  }
  if (first) throw std::runtime_error(path + " is not a runner progress file: it has no plan");
  return progress;
}

RunnerProgressWriter::RunnerProgressWriter(const std::string& path, const nlohmann::json& plan) : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  WriteLine(nlohmann::json{{"plan", plan}}.dump());
}

RunnerProgressWriter::RunnerProgressWriter(const std::string& path, std::uintmax_t complete_bytes) : path_(path) {
  std::error_code error;
  std::filesystem::resize_file(path, complete_bytes, error);
  if (error) throw std::runtime_error("cannot cut " + path + " back to its whole lines: " + error.message());
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
}

RunnerProgressWriter::~RunnerProgressWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void RunnerProgressWriter::Append(const EpisodeRecord& episode) { WriteLine(ToJson(episode).dump()); }

// One write(2) of the whole line (O_APPEND): a kill leaves the file with whole lines and
// at most one cut-off last line, which ReadRunnerProgress drops.
void RunnerProgressWriter::WriteLine(const std::string& line) {
  const std::string text = line + "\n";
  size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd_, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw std::runtime_error("cannot write " + path_ + ": " + std::strerror(errno));
    written += static_cast<size_t>(n);
  }
}

}  // namespace ems::analysis
