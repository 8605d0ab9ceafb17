#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "learning/action_chunk.h"
#include "learning/remote/websocket_config.h"
#include "robot/state_estimator.h"

namespace ems::learning {

// One camera view, RGB8, rows top-down.
struct CameraImage {
  std::string name;
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;
};

// What a policy sees at one tick. Learned policies use images, robot state and the
// instruction; planners (the expert) use the privileged world state instead.
struct Observation {
  int64_t episode_id = -1;
  int tick = 0;
  std::vector<CameraImage> images;
  robot::ArmState robot;                      // the first (for two: the left) arm
  std::vector<robot::ArmState> further_arms;  // the others, in order (empty for one arm)
  std::vector<double> sim_qpos;               // privileged: the whole world, empty for learned policies
  std::vector<double> sim_qvel;
  // The actions the fuser's queue still held when the decision opened, in the order they
  // run (7 per arm each; the FUSER_QUEUE message): filled for a policy whose
  // queued_inputs() > 0, which predicts past them.
  std::vector<float> queued_actions;
};

struct EpisodeInfo {
  int64_t episode_id = -1;
  std::string suite;
  std::string task_name;
  std::string instruction;
  uint64_t seed = 0;
  int max_steps = 0;
};

// The policy contract (DESIGN.md §5), free of any transport: the slow_policy and
// fast_policy processes adapt it to LCM, tests call it directly.
class Policy {
 public:
  virtual ~Policy() = default;
  // Called once per episode before the first Infer.
  virtual void StartEpisode(const EpisodeInfo& episode) = 0;
  // One inference. The chunk's rows beyond num_executable are redundant (fusion).
  virtual ActionChunk Infer(const Observation& observation) = 0;
  virtual bool needs_images() const = 0;
  virtual bool needs_sim_state() const = 0;
  // Human-readable: kind and model, for logs and results.
  virtual std::string description() const = 0;
  // Counters for the hosting process's status ("key=value ..."), e.g. a remote policy's
  // calls and failures by kind; empty for most kinds.
  virtual std::string status_detail() const { return ""; }
  // > 0: Infer reads observation.queued_actions (a model trained with --read-queue), so
  // the hosting process waits for the fuser's queue of the decision before it infers.
  virtual int queued_inputs() const { return 0; }
};

// The fast slot's default noise_seed_offset (the slow slot's is 0): two experts in one
// rig draw different waypoints.
constexpr uint64_t kFastSlotExpertSeedOffset = 7919;

// The slow slot's default chunk: 5 executable actions and 1 redundant one, for fusion at
// a handoff (DESIGN.md section 5; the launcher's slow_policy defaults say the same).
constexpr int kSlowSlotExecutable = 5;
constexpr int kSlowSlotRedundant = 1;

struct PolicyConfig {
  std::string kind = "expert";     // a registered kind (PolicyKinds())
  int executable_actions = 1;      // N executed per inference
  int redundant_actions = 0;       // extra predicted actions past N (1 in the slow slot, for fusion)
  uint64_t noise_seed_offset = 0;  // separates the noise of two experts in one rig
  std::string model_path;          // for model-file kinds
  // Expert only: re-derive the planner's phase from the world at every inference, for a
  // teacher that labels states another policy produced (DAgger relabelling): its own
  // actions were never executed, so its phase timers must not run on as if they had been.
  bool resync_every_inference = false;
  WebsocketPolicyConfig websocket;  // kind websocket: server URL, keys, image size, state layout, timeouts

  // The keys are the experiment's slot keys (slow_policy.executable, .model, ...).
  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("kind", &kind);
    archive->Visit("executable", &executable_actions);
    archive->Visit("redundant", &redundant_actions);
    archive->Visit("noise_seed_offset", &noise_seed_offset);
    archive->Visit("model", &model_path);
    archive->Visit("resync_every_inference", &resync_every_inference);
    archive->Visit("websocket", &websocket);
  }
};

// The registry of policy kinds: the one place to add a kind.
using PolicyFactory = std::function<std::unique_ptr<Policy>(const PolicyConfig&)>;
struct PolicyKind {
  std::string name;
  std::string description;
  PolicyFactory make;
};
const std::vector<PolicyKind>& PolicyKinds();
// Throws std::invalid_argument naming the unknown kind and the known ones, or the bad
// field of the config.
std::unique_ptr<Policy> MakePolicy(const PolicyConfig& config);

}  // namespace ems::learning
