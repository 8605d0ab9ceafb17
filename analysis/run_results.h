#pragma once

#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ems::analysis {

// One episode as the runner records it (results.json "episodes").
struct EpisodeRecord {
  std::string task;
  long long seed = 0;
  bool success = false;
  std::string reason;            // success, timeout, fault
  int steps = 0;                 // control ticks executed
  long long n_slow_actions = 0;  // executed actions per producing system
  long long n_fast_actions = 0;
  long long n_fused_actions = 0;
  long long slow_calls = 0;  // inferences per system
  long long fast_calls = 0;
  double inference_s_slow = 0;  // summed inference wall time per system
  double inference_s_fast = 0;
  double completion_s = 0;   // lockstep: sim seconds; realtime: wall seconds
  double wait_s = 0;         // time the arm had no action to execute
  long long idle_ticks = 0;  // ticks the arm held while a modelled inference was pending (SOURCE_WAIT)
  long long dropped_actions =
      0;  // executable chunk actions that never ran under their own decision (DroppedActionTally)
};

// Executable chunk actions that never ran under their own decision id: the stale ones
// dropped at a modelled delivery (`while_waiting: continue`), queued ones a newer chunk
// superseded, and ones blended into a newer chunk's action at an overlap. A decision's
// own actions are those of its slow chunk, or of its fast chunk when it has none (the
// extra fast step of a fast -> slow handoff is fused into the slow chunk's first action).
// Decisions from the last one that executed on are not counted: the episode may end
// while they still run. Always 0 with `while_waiting: hold`.
class DroppedActionTally {
 public:
  void OnChunk(int64_t decision_id, bool slow, int num_executable);
  // An executed action (SOURCE_SLOW, SOURCE_FAST or SOURCE_FUSED) of decision_id.
  void OnExecuted(int64_t decision_id);
  long long Count() const;

 private:
  struct Decision {
    int slow = -1, fast = -1;  // executable actions of each system's chunk, -1 without one
    long long executed = 0;
  };
  std::map<int64_t, Decision> decisions_;
  int64_t last_executed_ = 0;
};

struct RunSummary {
  double success_rate = 0;
  double rho_sw = 0;  // N_slow / N_fast over executed actions (fused excluded)
  double f_action_hz = 0;
  double mean_completion_s = 0;          // over every episode (a failure counts its whole length)
  double mean_success_completion_s = 0;  // over the successful episodes only (0 without any)
};

// `clock` is "lockstep" or "realtime": f_action is executed actions / summed inference
// wall time in lockstep, executed actions / summed completion wall time in realtime.
// rho_sw is +inf (JSON null) when no fast action was executed.
RunSummary Summarize(const std::vector<EpisodeRecord>& episodes, const std::string& clock);

nlohmann::json ToJson(const EpisodeRecord& episode);
EpisodeRecord EpisodeFromJson(const nlohmann::json& json);
nlohmann::json ResultsJson(const std::string& experiment, const std::string& clock, const std::string& system,
                           const std::vector<EpisodeRecord>& episodes);

// runner_progress.jsonl, the runner's record of a run so far (for a respawned runner and
// for sweeps), so that the runner keeps no finished episode in memory: the first line is
// {"plan": [[task, seed], ...]}, then one line per finished episode (ToJson), each
// appended whole and flushed. A last line without its newline was cut off mid-write and
// is not read.
inline constexpr const char* kRunnerProgressFile = "runner_progress.jsonl";

struct RunnerProgress {
  nlohmann::json plan = nlohmann::json::array();
  std::vector<EpisodeRecord> episodes;
  std::uintmax_t complete_bytes = 0;  // the file's length up to its last whole line
};

// Throws std::runtime_error naming the file when it cannot be read, its first line is not
// a plan, or a whole line is not an episode.
RunnerProgress ReadRunnerProgress(const std::string& path);

// Appends to runner_progress.jsonl, one whole line per call.
class RunnerProgressWriter {
 public:
  // A new file holding the plan.
  RunnerProgressWriter(const std::string& path, const nlohmann::json& plan);
  // An existing file, cut back to complete_bytes (a line cut off mid-write goes).
  RunnerProgressWriter(const std::string& path, std::uintmax_t complete_bytes);
  ~RunnerProgressWriter();
  RunnerProgressWriter(const RunnerProgressWriter&) = delete;
  RunnerProgressWriter& operator=(const RunnerProgressWriter&) = delete;

  void Append(const EpisodeRecord& episode);

 private:
  void WriteLine(const std::string& line);
  std::string path_;
  int fd_ = -1;
};

}  // namespace ems::analysis
