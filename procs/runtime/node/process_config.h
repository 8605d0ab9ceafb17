#pragma once

// The sections the launcher resolves from an experiment and hands a rig process as a
// file (run folder: config/<process>.json, the process's --config): one struct each,
// written and read through its Serialize (learning/config_archive.h), so a key is
// defined once for the launcher, the file and the process. The switcher's section is
// learning::SwitcherConfig itself.

#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "learning/config_archive.h"
#include "learning/latency_model.h"
#include "learning/policy.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/node/impairment.h"
#include "robot/arm_driver.h"

namespace ems::procs {

// ems_fuser: the queue, boundaries, re-requests and the modelled inference latencies.
struct FuserProcessConfig {
  std::string clock = "lockstep";        // lockstep | realtime
  bool fusion = true;                    // average actions at handoffs (off: the ablation)
  double rerequest_s = 1.0;              // an open boundary is re-published after this long unanswered
  int hold_after = 10;                   // lockstep: re-requests before a tick is commanded HOLD
  learning::LatencyConfig slow_latency;  // modelled inference latency of each slot (seed: the
  learning::LatencyConfig fast_latency;  // experiment's latency_seed)
  std::string while_waiting = "hold";    // hold: the arm stands while an inference is pending; continue: it
                                         // executes what the queue still holds
  int prefetch_ticks = 0;                // continue: open the next decision when the queue holds this many
  int fast_prefetch_ticks = -1;          // the same for a queue of the fast system's actions (-1: prefetch_ticks)
  std::string overlap = "incoming";      // continue: incoming | linear | exponential merge of an overlap
  double overlap_k = 0.01;               // exponential: ACT's exp(-k i) weights
  int action_dim = 7;                    // 7 per arm (the launcher sets it from the tasks)
  int slow_action_lead = 0;              // ticks from a slot's chunk's observation to its first action (the
  int fast_action_lead = 0;              // launcher sets them from the models' manifests, action_lead)

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("clock", &clock);
    archive->Visit("action_dim", &action_dim);
    archive->Visit("slow_action_lead", &slow_action_lead);
    archive->Visit("fast_action_lead", &fast_action_lead);
    archive->Visit("fusion", &fusion);
    archive->Visit("rerequest_s", &rerequest_s);
    archive->Visit("hold_after", &hold_after);
    archive->Visit("slow_latency", &slow_latency);
    archive->Visit("fast_latency", &fast_latency);
    archive->Visit("while_waiting", &while_waiting);
    archive->Visit("prefetch_ticks", &prefetch_ticks);
    archive->Visit("fast_prefetch_ticks", &fast_prefetch_ticks);
    archive->Visit("overlap", &overlap);
    archive->Visit("overlap_k", &overlap_k);
  }
};

// ems_policy: one policy in the slow or the fast slot.
struct PolicyProcessConfig {
  std::string clock = "lockstep";  // lockstep: infer on the decision tick's observation; realtime: the newest
  std::string slot = "fast";       // slow | fast
  learning::PolicyConfig policy;   // kind, executable, redundant, model, websocket, ...

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("clock", &clock);
    archive->Visit("slot", &slot);
    archive->Visit("policy", &policy);
  }
};

// ems_runner: the episodes to run and what to wait for.
struct RunnerProcessConfig {
  std::string experiment = "experiment";  // the name results.json carries
  std::string system;                     // label of the system under test in results
  std::string clock = "lockstep";         // lockstep | realtime
  std::string out;                        // results.json (runner_progress.jsonl beside it); required
  std::string suite = "spatial";          // every task of it when tasks is empty
  std::vector<std::string> tasks;
  int trials = 1;  // episodes per task; episode k of a task has seed seed_base + k
  long long seed_base = 0;
  std::string order = "tasks";      // tasks: every trial of a task, then the next; trials: trial k of every task
  std::vector<std::string> expect;  // processes whose heartbeat the first episode waits for
  std::string await_learner;        // after the last episode, wait for its learnt_through (online DQN)
  double startup_timeout_s = 60.0;  // the expected processes must be alive by then
  double stall_timeout_s = 30.0;    // an episode whose world shows no progress this long is a fault

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("experiment", &experiment);
    archive->Visit("system", &system);
    archive->Visit("clock", &clock);
    archive->Visit("out", &out);
    archive->Visit("suite", &suite);
    archive->Visit("tasks", &tasks);
    archive->Visit("trials", &trials);
    archive->Visit("seed_base", &seed_base);
    archive->Visit("order", &order);
    archive->Visit("expect", &expect);
    archive->Visit("await_learner", &await_learner);
    archive->Visit("startup_timeout_s", &startup_timeout_s);
    archive->Visit("stall_timeout_s", &stall_timeout_s);
  }
};

// ems_sim: the world's clock.
struct SimProcessConfig {
  std::string clock = "lockstep";  // lockstep | realtime
  double republish_s = 1.0;        // lockstep: a tick's SIM_STATE is re-sent after this long without a command
  bool wait_cameras = false;       // lockstep: a tick advances only once its CAMERAS are out (rendering on)
  int camera_lag = 2;              // wait_cameras: how many ticks the frames may trail (see ems_sim --help)

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("clock", &clock);
    archive->Visit("republish_s", &republish_s);
    archive->Visit("wait_cameras", &wait_cameras);
    archive->Visit("camera_lag", &camera_lag);
  }
};

// ems_renderer: the views rendered at every SIM_STATE.
struct RendererProcessConfig {
  int size = 128;                                                   // square side of every view, px
  std::vector<std::string> cameras = {"agentview", "eye_in_hand"};  // the scene's camera names
  int jpeg_quality = 0;                                             // 0: raw RGB; 1..100: JPEG
  bool parallel_views = false;                                      // each view on its own thread
  int llvmpipe_threads = 0;                                         // Mesa's rasteriser threads; 0: the calling thread

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("size", &size);
    archive->Visit("cameras", &cameras);
    archive->Visit("jpeg_quality", &jpeg_quality);
    archive->Visit("parallel_views", &parallel_views);
    archive->Visit("llvmpipe_threads", &llvmpipe_threads);
  }
};

// ems_arm_driver: the watchdog and, for DART collection, the disturbance it adds.
struct ArmDriverProcessConfig {
  std::string clock = "lockstep";          // lockstep | realtime
  double watchdog_s = 0.04;                // realtime: a tick without a command this long gets a hold
  robot::ActionPerturbation perturbation;  // DART: Gaussian noise on the executed motion entries (off)
  std::string robot = "panda";             // the arm (robot/arm_model.h), the experiment's `robot`

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("clock", &clock);
    archive->Visit("robot", &robot);
    archive->Visit("watchdog_s", &watchdog_s);
    archive->Visit("perturbation", &perturbation);
  }
};

// ems_relay: which channels cross the link each way, the link's impairment, where its
// counters go. Its two sides' URLs and bus plans are transport flags.
struct RelayProcessConfig {
  std::vector<std::string> to_remote;    // heard on the rig's side, delivered on the remote side
  std::vector<std::string> from_remote;  // the other way
  ImpairmentConfig link;                 // delay, jitter, loss, duplication, reordering, seed
  std::string stats;                     // counters per direction and channel (JSON); empty: none

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("to_remote", &to_remote);
    archive->Visit("from_remote", &from_remote);
    archive->Visit("link", &link);
    archive->Visit("stats", &stats);
  }
};

// A process's --config file read over T's defaults; errors name the file and the key.
template <typename T>
T ReadProcessConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("--config " + path + ": cannot read the file");
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(text.str());
  } catch (const nlohmann::json::exception& error) {
    throw std::invalid_argument("--config " + path + ": not JSON (" + error.what() + ")");
  }
  return learning::ConfigFromJson<T>(json, path);
}

// Throws std::invalid_argument unless `clock` is lockstep or realtime.
inline void RequireClock(const std::string& clock) {
  if (clock != "lockstep" && clock != "realtime") {
    throw std::invalid_argument("clock: expected lockstep or realtime, got '" + clock + "'");
  }
}

// A node's settings from its flags: --config FILE over T's defaults (a node that cannot
// run on the defaults alone passes `required`). With --print-config, T's defaults are
// printed as JSON (a file to start from) and nullopt returned: the main then exits 0.
template <typename T>
std::optional<T> NodeSettings(const Flags& flags, bool required = false) {
  if (flags.Has("print-config")) {
    std::printf("%s\n", learning::ConfigToJson(T()).dump(2).c_str());
    return std::nullopt;
  }
  if (flags.Has("config")) return ReadProcessConfig<T>(flags.Get("config", ""));
  if (required)
    throw std::invalid_argument("--config FILE is required (the process's section; --print-config: its keys)");
  return T();
}

}  // namespace ems::procs
