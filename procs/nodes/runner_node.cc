// runner: runs an experiment (tasks x trials, seeded), one episode at a time: waits
// until every expected process is alive, publishes TASK and EPISODE_CONTROL, watches
// the episode's messages to count actions and inference time, and writes
// results.json when all episodes are done; then shuts the set down.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "analysis/run_results.h"
#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/boundary_t.hpp"
#include "ems/episode_control_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/process_status_t.hpp"
#include "ems/task_t.hpp"
#include "logger/log_dispatch.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/node/channels.h"
#include "procs/runtime/node/lcm_node.h"
#include "procs/runtime/node/process_config.h"
#include "sim/task.h"
#include "robot/control_tick.h"

namespace ems::procs {
namespace {

constexpr const char* kUsage =
    R"(usage: ems_runner --lcm-url URL [--lcm-buses CH=PORT,...] --config FILE [--print-config]

FILE: the runner's section as the launcher resolves it (the run folder's
config/runner.json; procs/runtime/node/process_config.h, RunnerProcessConfig):
experiment, system, clock, out, suite, tasks, trials, seed_base, order, expect,
await_learner, startup_timeout_s, stall_timeout_s.
--print-config prints the defaults of that section as JSON (a file to start from).

Episode k of task i uses seed seed_base + k (the same seeds for every task). order
tasks (default) runs every trial of a task before the next task; trials runs trial k
of every task, then trial k + 1. await_learner NAME: after the last episode the run
ends only once NAME's heartbeat reports learnt_through=<the last episode> (a switcher
learning online), or after stall_timeout_s.
An episode whose world shows no progress for stall_timeout_s (default 30) seconds is
ended as a fault: the runner STOPs it and records the ticks the world reports having
executed (the log's count), or the last commanded tick + 1 when the world does not
answer within 2 s. An episode whose world restarts (a new sim pid in PROCESS_STATUS)
is recorded as a fault at once at its last commanded tick; the next episode goes on.
After every episode the runner appends it to runner_progress.jsonl beside out (a
line with the plan, then a line per finished episode); results.json is built from that
file at the end. A respawned runner (EMS_INCARNATION > 0) resumes from it: the
finished episodes are kept, and the episode that was running is taken over where it
is, its counts so far recovered from the run's log (log.lcm and its parts); without a
log it is stopped and run again.
)";

struct PlannedEpisode {
  const sim::TaskSpec* task;
  long long seed;
};

class RunnerProcess {
 public:
  RunnerProcess(LcmNode& node, const RunnerProcessConfig& config)
      : node_(node),
        experiment_(config.experiment),
        system_(config.system),
        clock_(config.clock),
        out_path_(config.out),
        expected_(config.expect),
        learner_(config.await_learner),
        startup_timeout_s_(config.startup_timeout_s),
        stall_timeout_s_(config.stall_timeout_s) {
    if (out_path_.empty()) throw std::invalid_argument("out is required (the results.json path)");
    const std::vector<std::string>& names = config.tasks;
    std::vector<const sim::TaskSpec*> tasks;
    if (names.empty()) {
      tasks = sim::TasksInSuite(config.suite);
      if (tasks.empty()) throw std::invalid_argument("no tasks in suite '" + config.suite + "'");
    } else {
      for (const std::string& name : names) tasks.push_back(&sim::FindTask(name));
    }
    const int trials = config.trials;
    if (trials < 1) throw std::invalid_argument("trials must be >= 1");
    const long long seed_base = config.seed_base;
    // tasks: every trial of a task, then the next task; trials: trial k of every task,
    // then trial k + 1 (what a switcher learning online needs: no task drifts away).
    if (config.order != "tasks" && config.order != "trials") {
      throw std::invalid_argument("order: expected tasks or trials, got '" + config.order + "'");
    }
    if (config.order == "tasks") {
      for (const sim::TaskSpec* task : tasks) {
        for (int k = 0; k < trials; ++k) plan_.push_back({task, seed_base + k});
      }
    } else {
      for (int k = 0; k < trials; ++k) {
        for (const sim::TaskSpec* task : tasks) plan_.push_back({task, seed_base + k});
      }
    }
    node_.Subscribe<process_status_t>(channels::kProcessStatus, [this](const process_status_t& m) {
      alive_.insert(m.name);
      refusals_[m.name][m.pid] = {m.bad_messages, m.stale_messages, m.rejected_actions};
      details_[m.name] = m.detail;
      if (m.name == "sim") OnWorldStatus(m);
    });
    node_.Subscribe<episode_t>(channels::kEpisode, [this](const episode_t& m) { OnEpisode(m); });
    node_.Subscribe<arm_command_t>(channels::kArmCommand, [this](const arm_command_t& m) { OnCommand(m); });
    node_.Subscribe<action_chunk_t>(channels::kActionSlow, [this](const action_chunk_t& m) { OnChunk(m); });
    node_.Subscribe<action_chunk_t>(channels::kActionFast, [this](const action_chunk_t& m) { OnChunk(m); });
    node_.Subscribe<boundary_t>(channels::kBoundary, [this](const boundary_t& m) {
      if (m.episode_id == episode_id() && m.request_count == 1) boundary_wall_s_ = MonotonicS();
    });
    started_s_ = MonotonicS();
    const std::filesystem::path run_dir = std::filesystem::path(out_path_).parent_path();
    progress_path_ = (run_dir / analysis::kRunnerProgressFile).string();
    log_path_ = (run_dir / "log.lcm").string();
    const char* incarnation = std::getenv("EMS_INCARNATION");
    resume_pending_ = incarnation != nullptr && std::atoi(incarnation) > 0 && std::filesystem::exists(progress_path_);
    if (resume_pending_) {
      LoadProgress();
      // From the subscription on, the running episode's messages count (the log's copies
      // of them are ignored at the resume); only what came before is taken from the log.
      if (index_ < plan_.size()) BeginRecord();
    } else {
      // Written before the first episode: a runner killed in it resumes too.
      progress_ = std::make_unique<analysis::RunnerProgressWriter>(progress_path_, PlanJson());
    }
  }

  void Periodic() {
    const double now = MonotonicS();
    if (!ready_) {
      bool all = true;
      for (const std::string& name : expected_) all = all && alive_.count(name);
      if (all) {
        ready_ = true;
        node_.Log("all " + std::to_string(expected_.size()) + " processes alive; " + std::to_string(plan_.size()) +
                  " episodes to run");
        if (resume_pending_) {
          Resume();
        } else {
          StartNext();
        }
      } else if (now - started_s_ > startup_timeout_s_) {
        std::string missing;
        for (const std::string& name : expected_) {
          if (!alive_.count(name)) missing += " " + name;
        }
        throw std::runtime_error("processes not alive after " + std::to_string(startup_timeout_s_) + " s:" + missing);
      }
      return;
    }
    if (learner_wait_s_ >= 0 && !done_) {
      if (!LearnerBehind() || now - learner_wait_s_ > stall_timeout_s_) {
        if (LearnerBehind())
          node_.Log(learner_ + " had not learnt from the last episode after " + std::to_string(stall_timeout_s_) +
                    " s; stopping anyway");
        learner_.clear();
        StartNext();
      }
      return;
    }
    if (!in_episode_) return;
    if (!started_episode_ && now - reset_sent_s_ > 2.0) {
      ++resets_resent_;
      node_.status().detail = "resets_resent=" + std::to_string(resets_resent_);
      SendReset();  // the world may have been restarted and missed it
    }
    if (now - task_sent_s_ > 1.0) PublishTask();  // for processes that restarted mid-episode
    if (stop_sent_s_ >= 0 && now - stop_sent_s_ > kStopAnswerS) {
      // The world did not answer the STOP (it may be the process that is gone): the
      // episode ends at the last commanded tick.
      Finish(false, "fault", last_tick_ + 1);
      return;
    }
    if (started_episode_ && stop_sent_s_ < 0 && now - progress_s_ > stall_timeout_s_) {
      node_.Log("episode " + std::to_string(episode_id()) + " stalled at tick " + std::to_string(last_tick_));
      episode_control_t stop{};
      stop.utime = WallTimeUs();
      stop.episode_id = episode_id();
      stop.command = episode_control_t::COMMAND_STOP;
      node_.Publish(channels::kEpisodeControl, stop);
      // The world's EPISODE end answers with the ticks it executed (the log's count too).
      stop_sent_s_ = now;
    }
  }

  bool done() const { return done_; }

 private:
  int64_t episode_id() const { return static_cast<int64_t>(index_) + 1; }

  // Whether --await-learner's heartbeat has not yet reported learnt_through (the last
  // episode it trained on) at the plan's last episode.
  bool LearnerBehind() const {
    const auto detail = details_.find(learner_);
    if (detail == details_.end()) return true;
    const std::string key = "learnt_through=";
    const size_t at = detail->second.find(key);
    if (at == std::string::npos) return true;
    return std::atoll(detail->second.c_str() + at + key.size()) < static_cast<long long>(plan_.size());
  }

  void StartNext() {
    if (index_ >= plan_.size()) {
      // A learning switcher trains on each episode's END: the set stops only once it has
      // learnt from the last one (else stopping may drop that END unhandled).
      if (!learner_.empty() && LearnerBehind()) {
        if (learner_wait_s_ < 0) learner_wait_s_ = MonotonicS();
        return;
      }
      WriteResults();
      episode_control_t shutdown{};
      shutdown.utime = WallTimeUs();
      shutdown.command = episode_control_t::COMMAND_SHUTDOWN;
      node_.Publish(channels::kEpisodeControl, shutdown);
      done_ = true;
      node_.Stop();
      return;
    }
    BeginRecord();
    SendReset();
  }

  // A fresh record and counters for episode index_, not yet started.
  void BeginRecord() {
    current_ = analysis::EpisodeRecord();
    current_.task = plan_[index_].task->name;
    current_.seed = plan_[index_].seed;
    commanded_ticks_.clear();
    chunks_seen_.clear();
    dropped_ = analysis::DroppedActionTally();
    holds_ = 0;
    last_tick_ = 0;
    boundary_wall_s_ = -1;
    stop_sent_s_ = -1;
    in_episode_ = true;
    started_episode_ = false;
    node_.status().episode_id = episode_id();
  }

  nlohmann::json PlanJson() const {
    nlohmann::json plan = nlohmann::json::array();
    for (const PlannedEpisode& e : plan_) plan.push_back({e.task->name, e.seed});
    return plan;
  }

  // runner_progress.jsonl: the plan, then a line per finished episode, appended as each
  // ends, so the runner holds no finished episode in memory (results.json is built from
  // the file at the end). Keeping them, and the file's text, grew its RSS by 0.8 KB per
  // episode: +7.8 % from episode 500 to 1000 of the soak.
  void LoadProgress() {
    analysis::RunnerProgress progress = analysis::ReadRunnerProgress(progress_path_);
    if (progress.plan != PlanJson()) {
      throw std::runtime_error(progress_path_ + " was written for another plan of episodes");
    }
    index_ = progress.episodes.size();
    progress_ = std::make_unique<analysis::RunnerProgressWriter>(progress_path_, progress.complete_bytes);
  }

  // A respawned runner: the world may be in the middle of episode index_. Its messages so
  // far are in the log; replaying them through the live handlers (which ignore copies of
  // a tick or a chunk they have seen) gives its counts, and the episode goes on where it
  // is. An episode that ended meanwhile is finished from the log.
  void Resume() {
    node_.Log("respawned: " + std::to_string(index_) + " of " + std::to_string(plan_.size()) + " episodes done before");
    if (index_ >= plan_.size()) {
      StartNext();
      return;
    }
    if (!std::filesystem::exists(log_path_)) {
      // Nothing to recover the counts from: the episode is stopped and run again.
      node_.Log("no log to resume episode " + std::to_string(episode_id()) + " from: it runs again");
      resume_pending_ = false;
      BeginRecord();
      episode_control_t stop{};
      stop.utime = WallTimeUs();
      stop.episode_id = episode_id();
      stop.command = episode_control_t::COMMAND_STOP;
      node_.Publish(channels::kEpisodeControl, stop);
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      SendReset();
      return;
    }
    // Subscribed already, so what arrives from now on is handled live; what came before
    // is in the log once the logger has flushed (every 20 ms).
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const int64_t now_us = WallTimeUs();
    const size_t resumed_index = index_;
    logger::LogDispatcher replay;
    replay.On<episode_t>(channels::kEpisode, [&](const episode_t& m, const lcm::LogEvent& event) {
      const bool starts = m.event == episode_t::EVENT_START && !started_episode_;
      OnEpisode(m);
      // Realtime completion counts from when the episode really started.
      if (starts && started_episode_) episode_wall_start_s_ = MonotonicS() - (now_us - event.timestamp) * 1e-6;
    });
    replay.On<arm_command_t>(channels::kArmCommand,
                             [&](const arm_command_t& m, const lcm::LogEvent&) { OnCommand(m); });
    replay.On<action_chunk_t>(channels::kActionSlow,
                              [&](const action_chunk_t& m, const lcm::LogEvent&) { OnChunk(m); });
    replay.On<action_chunk_t>(channels::kActionFast,
                              [&](const action_chunk_t& m, const lcm::LogEvent&) { OnChunk(m); });
    replay.Run(log_path_);
    resume_pending_ = false;
    // An END that came live before the resume, while the log could not show it yet.
    if (index_ == resumed_index && started_episode_ && early_end_) OnEpisode(*early_end_);
    early_end_.reset();
    progress_s_ = MonotonicS();
    if (index_ != resumed_index) {  // it ended while no runner watched; the next one is under way
      node_.Log("episode " + std::to_string(resumed_index + 1) +
                " ended while no runner watched: recorded from the log");
      return;
    }
    if (started_episode_) {
      node_.Log("resumed episode " + std::to_string(episode_id()) + " at tick " + std::to_string(last_tick_) +
                " with its counts from the log");
    } else {
      SendReset();
    }
  }

  void SendReset() {
    PublishTask();
    const sim::TaskSpec& task = *plan_[index_].task;
    episode_control_t reset{};
    reset.utime = WallTimeUs();
    reset.episode_id = episode_id();
    reset.command = episode_control_t::COMMAND_RESET;
    reset.suite = task.suite;
    reset.task_name = task.name;
    reset.seed = plan_[index_].seed;
    reset.max_steps = task.max_steps;
    node_.Publish(channels::kEpisodeControl, reset);
    reset_sent_s_ = MonotonicS();
  }

  void PublishTask() {
    const sim::TaskSpec& task = *plan_[index_].task;
    task_t message{};
    message.utime = WallTimeUs();
    message.episode_id = episode_id();
    message.suite = task.suite;
    message.task_name = task.name;
    message.task_index = 0;
    const auto suite_tasks = sim::TasksInSuite(task.suite);
    for (size_t i = 0; i < suite_tasks.size(); ++i) {
      if (suite_tasks[i] == &task) message.task_index = static_cast<int32_t>(i);
    }
    message.instruction = task.instruction;
    message.seed = plan_[index_].seed;
    message.max_steps = task.max_steps;
    node_.Publish(channels::kTask, message);
    task_sent_s_ = MonotonicS();
  }

  void OnEpisode(const episode_t& m) {
    if (!in_episode_ || m.episode_id != episode_id()) return;
    if (m.event == episode_t::EVENT_START) {
      if (!started_episode_) {
        started_episode_ = true;
        episode_wall_start_s_ = MonotonicS();
        progress_s_ = episode_wall_start_s_;
      }
      return;
    }
    if (m.event == episode_t::EVENT_END && !started_episode_ && resume_pending_) early_end_ = m;
    if (m.event == episode_t::EVENT_END && started_episode_) {
      std::string reason = m.reason;
      if (!m.success && holds_ > 0) reason = "fault";
      Finish(m.success, reason, m.steps);
    }
  }

  // A respawned world has lost the running episode (its state is gone): the episode is
  // recorded as a fault at once, not after the stall limit, and the run goes on with the
  // next one (which the new world is RESET into).
  void OnWorldStatus(const process_status_t& m) {
    const int previous = world_pid_;
    world_pid_ = m.pid;
    if (previous <= 0 || m.pid == previous || !in_episode_ || !started_episode_ || stop_sent_s_ >= 0) return;
    node_.Log("episode " + std::to_string(episode_id()) + ": the world restarted (pid " + std::to_string(previous) +
              " -> " + std::to_string(m.pid) + ") and lost it at tick " + std::to_string(last_tick_) +
              "; recorded as a fault");
    Finish(false, "fault", last_tick_ + 1);
  }

  void OnCommand(const arm_command_t& m) {
    if (!in_episode_ || m.episode_id != episode_id() || !commanded_ticks_.insert(m.tick).second) return;
    progress_s_ = MonotonicS();
    last_tick_ = std::max(last_tick_, m.tick);
    if (m.source == arm_command_t::SOURCE_SLOW || m.source == arm_command_t::SOURCE_FAST ||
        m.source == arm_command_t::SOURCE_FUSED) {
      dropped_.OnExecuted(m.decision_id);
    }
    switch (m.source) {
      case arm_command_t::SOURCE_SLOW:
        ++current_.n_slow_actions;
        break;
      case arm_command_t::SOURCE_FAST:
        ++current_.n_fast_actions;
        break;
      case arm_command_t::SOURCE_FUSED:
        ++current_.n_fused_actions;
        break;
      case arm_command_t::SOURCE_WAIT:
        ++current_.idle_ticks;
        break;
      default:
        ++holds_;
        break;
    }
    if (clock_ == "lockstep" && boundary_wall_s_ >= 0) {
      current_.wait_s += MonotonicS() - boundary_wall_s_;
      boundary_wall_s_ = -1;
    }
  }

  void OnChunk(const action_chunk_t& m) {
    if (!in_episode_ || m.episode_id != episode_id()) return;
    if (!chunks_seen_.insert({m.decision_id, m.source}).second) return;  // a re-sent chunk
    progress_s_ = MonotonicS();
    dropped_.OnChunk(m.decision_id, m.source == action_chunk_t::SOURCE_SLOW, m.num_executable);
    if (m.source == action_chunk_t::SOURCE_SLOW) {
      ++current_.slow_calls;
      current_.inference_s_slow += m.inference_us * 1e-6;
    } else {
      ++current_.fast_calls;
      current_.inference_s_fast += m.inference_us * 1e-6;
    }
  }

  void Finish(bool success, const std::string& reason, int steps) {
    current_.success = success;
    current_.reason = reason;
    current_.steps = steps;
    current_.dropped_actions = dropped_.Count();
    if (clock_ == "lockstep") {
      current_.completion_s = steps * robot::kControlPeriodS;
    } else {
      current_.completion_s = MonotonicS() - episode_wall_start_s_;
      const long long idle_ticks = std::max<long long>(0, steps - static_cast<long long>(commanded_ticks_.size()));
      current_.wait_s = idle_ticks * robot::kControlPeriodS;
    }
    node_.Log(current_.task + " seed " + std::to_string(current_.seed) + ": " + reason + " in " +
              std::to_string(steps) + " steps (slow " + std::to_string(current_.n_slow_actions) + ", fast " +
              std::to_string(current_.n_fast_actions) + ", fused " + std::to_string(current_.n_fused_actions) + ")");
    progress_->Append(current_);
    in_episode_ = false;
    ++index_;
    StartNext();
  }

  void WriteResults() {
    std::ofstream out(out_path_);
    if (!out) throw std::runtime_error("cannot write " + out_path_);
    nlohmann::json results =
        analysis::ResultsJson(experiment_, clock_, system_, analysis::ReadRunnerProgress(progress_path_).episodes);
    // What every process refused, from its last heartbeat (summed over its incarnations;
    // the runner's own counts as of now).
    const process_status_t& own = node_.status();
    refusals_[own.name][own.pid] = {own.bad_messages, own.stale_messages, own.rejected_actions};
    nlohmann::json processes = nlohmann::json::object();
    for (const auto& [name, by_pid] : refusals_) {
      Refusals total;
      for (const auto& [pid, r] : by_pid) {
        total.bad += r.bad, total.stale += r.stale, total.rejected += r.rejected;
      }
      processes[name] = {{"incarnations", by_pid.size()},
                         {"bad_messages", total.bad},
                         {"stale_messages", total.stale},
                         {"rejected_actions", total.rejected}};
      // The process's own counters ("key=value ..."), from its last heartbeat.
      const auto detail = details_.find(name);
      if (detail != details_.end() && !detail->second.empty()) processes[name]["detail"] = detail->second;
    }
    results["processes"] = processes;
    out << results.dump(2) << '\n';
  }

  struct Refusals {
    int64_t bad = 0, stale = 0, rejected = 0;
  };
  std::map<std::string, std::map<int32_t, Refusals>> refusals_;  // PROCESS_STATUS counters by name and pid
  std::map<std::string, std::string> details_;                   // the last PROCESS_STATUS detail by name

  LcmNode& node_;
  std::string experiment_, system_, clock_, out_path_, progress_path_, log_path_;
  bool resume_pending_ = false;         // respawned, Resume() not run yet
  std::optional<episode_t> early_end_;  // the running episode's END, seen live before Resume()
  std::vector<std::string> expected_;
  std::string learner_;         // --await-learner: a process that learns from each episode
  double learner_wait_s_ = -1;  // when the run's end began waiting for it, -1 before
  double startup_timeout_s_, stall_timeout_s_;
  std::vector<PlannedEpisode> plan_;
  size_t index_ = 0;
  std::set<std::string> alive_;
  bool ready_ = false, in_episode_ = false, started_episode_ = false, done_ = false;
  static constexpr double kStopAnswerS = 2.0;  // how long a STOP waits for the world's EPISODE end
  double stop_sent_s_ = -1;                    // a stalled episode's STOP, -1 when none is pending
  int world_pid_ = -1;                         // the sim's pid from PROCESS_STATUS
  double started_s_ = 0, reset_sent_s_ = 0, task_sent_s_ = 0, progress_s_ = 0, episode_wall_start_s_ = 0,
         boundary_wall_s_ = -1;
  int last_tick_ = 0;
  int64_t holds_ = 0, resets_resent_ = 0;
  analysis::EpisodeRecord current_;
  std::set<int> commanded_ticks_;
  std::set<std::pair<int64_t, int8_t>> chunks_seen_;
  analysis::DroppedActionTally dropped_;
  std::unique_ptr<analysis::RunnerProgressWriter> progress_;  // runner_progress.jsonl
};

}  // namespace
}  // namespace ems::procs

int main(int argc, char** argv) {
  using namespace ems::procs;
  return ems::procs::RunMain("ems_runner", [&] {
    Flags flags(argc, argv, kUsage, {"lcm-url", "lcm-buses", "name", "config"}, {"print-config"});
    const auto settings_or_none = NodeSettings<RunnerProcessConfig>(flags, true);
    if (!settings_or_none) return 0;
    const RunnerProcessConfig& settings = *settings_or_none;
    RequireClock(settings.clock);
    LcmNode node(flags.Get("name", "runner"), flags.Get("lcm-url", ""), flags.Get("lcm-buses", ""));
    RunnerProcess process(node, settings);
    node.Run([&] { process.Periodic(); }, 0.02);
    return process.done() ? 0 : 3;
  });
}
