#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "learning/policy.h"
#include "robot/state_estimator.h"

namespace ems::learning {

constexpr int8_t kSystemFast = 0;
constexpr int8_t kSystemSlow = 1;
constexpr int8_t kSystemNone = -1;  // before the first action of an episode

// What the switcher sees at a decision boundary: the robot state only (not images).
struct SwitchInput {
  int64_t decision_id = 0;   // restarts at 1 each episode
  int64_t episode_seed = 0;  // the episode's world seed and task (task_t), which name the
  int task_index = 0;        // episode independently of the run it is in
  int tick = 0;
  int max_steps = 0;
  int8_t previous_system = kSystemNone;
  robot::ArmState state;                      // the first (with two arms, the left) arm
  std::vector<robot::ArmState> further_arms;  // the others, in order (robot_state_t's)

  std::vector<robot::ArmState> arms() const {  // every arm, the first one first
    std::vector<robot::ArmState> all = {state};
    all.insert(all.end(), further_arms.begin(), further_arms.end());
    return all;
  }
  void SetArms(const std::vector<robot::ArmState>& all) {  // `all` not empty
    state = all.front();
    further_arms.assign(all.begin() + 1, all.end());
  }
};

struct SwitchOutput {
  int8_t system = kSystemFast;
  std::vector<float> q_values;  // per system, empty for fixed schedules
  std::vector<float> state;     // the state vector the decision used
};

// How an episode ended (from the world's EPISODE END), for switchers that learn.
struct SwitchEpisodeEnd {
  int steps = 0;  // ticks executed
  bool success = false;
  std::string reason;  // success, timeout, fault
  std::string task;
  SwitchInput last;             // the newest robot state of the episode (tick, max_steps set)
  std::vector<int> idle_ticks;  // ticks commanded WAIT (a modelled inference pending)
};

// Picks the system that runs next; transport-free (the switcher process adapts it).
class Switcher {
 public:
  virtual ~Switcher() = default;
  virtual void StartEpisode() = 0;
  virtual SwitchOutput Decide(const SwitchInput& input) = 0;
  virtual std::string algorithm() const = 0;
  // Learning switchers turn the episode into transitions and train; others ignore it.
  virtual void EndEpisode(const SwitchEpisodeEnd&) {}
  // Called once before the process exits: learning switchers save their state.
  virtual void Stop() {}
  // The arms its state reads (0: none, a schedule) and the robot whose joint ranges
  // normalise it ("": fixed by a trained model's manifest), for the launcher's checks.
  virtual int state_arms() const { return 0; }
  virtual std::string state_robot() const { return ""; }
};

struct SwitcherConfig {
  std::string kind = "always-fast";             // a registered kind (SwitcherKinds())
  int every_k = 4;                              // every-k: slow once every k chunk-slots
  int slow_chunk_length = kSlowSlotExecutable;  // executed actions per slow chunk (a chunk-slot)
  double slow_probability = 0.2;                // random: chance of slow at each boundary
  // random: if not empty, each episode draws its own chance from these (hash of seed,
  // episode seed, task), so behaviour data mixes nearly-fast and nearly-slow episodes.
  std::vector<double> slow_probabilities;
  uint64_t seed = 0;      // random: the draw hashes (seed, episode seed, task, decision)
  std::string model_dir;  // dqn, iql: the trained model folder (manifest.json + weights)
  std::string train_dir;  // dqn: learn online into this folder (train_config.json there)
  double slow_bias = 0;   // dqn, iql model: added to the slow action's score (rl::SwitcherModel)

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("kind", &kind);
    archive->Visit("every_k", &every_k);
    archive->Visit("slow_chunk_length", &slow_chunk_length);
    archive->Visit("slow_probability", &slow_probability);
    archive->Visit("slow_probabilities", &slow_probabilities);
    archive->Visit("seed", &seed);
    archive->Visit("model", &model_dir);
    archive->Visit("train_dir", &train_dir);
    archive->Visit("slow_bias", &slow_bias);
  }
};

using SwitcherFactory = std::function<std::unique_ptr<Switcher>(const SwitcherConfig&)>;
struct SwitcherKind {
  std::string name;
  std::string description;
  SwitcherFactory make;
};
// The registry of switcher algorithms: the one place to add one.
const std::vector<SwitcherKind>& SwitcherKinds();
std::unique_ptr<Switcher> MakeSwitcher(const SwitcherConfig& config);

}  // namespace ems::learning
