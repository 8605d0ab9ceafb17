// arm_driver: ARM_COMMAND (7-D OSC_POSE action) -> JOINT_COMMAND (IK joint targets)
// with the NaN/range guard, workspace and joint-limit clamps, and (realtime) a
// watchdog that holds the pose when no command comes within its period.
#include <algorithm>
#include <cstdio>
#include <vector>
#include <optional>
#include <stdexcept>

#include "ems/arm_command_t.hpp"
#include "ems/arm_joints_t.hpp"
#include "ems/driver_status_t.hpp"
#include "ems/joint_command_t.hpp"
#include "procs/runtime/flags.h"
#include "procs/runtime/node/channels.h"
#include "lcmtypes/convert.h"
#include "procs/runtime/node/lcm_node.h"
#include "procs/runtime/node/process_config.h"
#include "robot/arm_driver.h"
#include "sim/world.h"

namespace ems::procs {
namespace {

constexpr const char* kUsage =
    R"(usage: ems_arm_driver --lcm-url URL [--lcm-buses CH=PORT,...] [--config FILE] [--print-config]

FILE: the arm driver's section as the launcher resolves it (the run folder's
config/arm_driver.json; procs/runtime/node/process_config.h, ArmDriverProcessConfig):
clock, robot (panda | rm75: whose IK it runs), watchdog_s, perturbation
{translation_std, rotation_std, seed}.
--print-config prints the defaults of that section as JSON (a file to start from).

Refused actions (non-finite, outside [-1, 1], wrong size) are counted in
DRIVER_STATUS and produce no joint command (lockstep) or a hold (realtime).
Realtime: when a tick's ARM_JOINTS gets no command within watchdog_s seconds (default
0.04), the driver publishes a hold (the measured joints) and counts it.
perturbation: for collecting DART demonstrations, adds Gaussian noise (action units,
deterministic in seed, episode and tick) to the motion entries it executes; the log
keeps the commanded action as the label. Off by default.
)";

class ArmDriverProcess {
 public:
  ArmDriverProcess(LcmNode& node, bool lockstep, double watchdog_s, const std::string& robot,
                   const robot::ArmDriverConfig& config)
      : node_(node), lockstep_(lockstep), watchdog_s_(watchdog_s), model_(robot::ArmByName(robot)), config_(config) {
    EnsureArms(1);
    node_.Subscribe<arm_joints_t>(channels::kArmJoints, [this](const arm_joints_t& m) { OnJoints(m); });
    node_.Subscribe<arm_command_t>(channels::kArmCommand, [this](const arm_command_t& m) { OnCommand(m); });
  }

  void Periodic() {
    if (!lockstep_ && joints_ && last_commanded_tick_ < joints_->tick &&
        MonotonicS() - joints_received_s_ > watchdog_s_) {
      drivers_[0].CountWatchdogHold();
      PublishHold(joints_->tick);
    }
    if (MonotonicS() - last_status_s_ > 0.5) PublishStatus();
  }

 private:
  // One driver per arm of the world (from ARM_JOINTS' num_arms), each on its own base.
  void EnsureArms(int arms) {
    if (static_cast<int>(drivers_.size()) == arms) return;
    drivers_.clear();
    for (int arm = 0; arm < arms; ++arm) drivers_.emplace_back(sim::SceneArm(model_, arms, arm), config_);
    finger_target_m_.assign(arms, robot::kGripperMaxOpeningM);
  }

  int arms() const { return static_cast<int>(drivers_.size()); }

  robot::JointVector Measured(int arm) const {
    robot::JointVector q;
    for (int i = 0; i < robot::kArmDof; ++i) q[i] = joints_->position_rad[robot::kArmDof * arm + i];
    return q;
  }

  // (episode a, tick a) comes before (episode b, tick b).
  static bool Before(int64_t episode_a, int tick_a, int64_t episode_b, int tick_b) {
    return episode_a < episode_b || (episode_a == episode_b && tick_a < tick_b);
  }

  void OnJoints(const arm_joints_t& m) {
    const std::string problem = ArmJointsProblem(m);
    if (!problem.empty()) {  // never turn NaN joints into joint commands
      ++node_.status().bad_messages;
      last_error_ = "ARM_JOINTS refused: " + problem;
      return;
    }
    if (joints_ && Before(m.episode_id, m.tick, joints_->episode_id, joints_->tick)) {
      ++node_.status().stale_messages;  // an older episode or tick: the world has moved on
      return;
    }
    if (joints_ && m.episode_id == joints_->episode_id && m.tick == joints_->tick) {
      joints_ = m;  // the sim's re-publish of this tick: the newest valid copy is the one acted on
      return;
    }
    if (!joints_ || m.episode_id != joints_->episode_id) {
      EnsureArms(m.num_arms);
      last_commanded_tick_ = -1;
      for (int arm = 0; arm < m.num_arms; ++arm) finger_target_m_[arm] = m.finger_position_m[2 * arm];
      node_.status().episode_id = m.episode_id;
    }
    joints_ = m;
    joints_received_s_ = MonotonicS();
    // A command that came before its tick's joints (ARM_JOINTS on a bus of its own) is
    // carried out now; one for a tick the world has passed is stale.
    if (early_command_) {
      const arm_command_t early = *early_command_;
      early_command_.reset();
      OnCommand(early);
    }
  }

  void OnCommand(const arm_command_t& m) {
    if (!joints_ || Before(joints_->episode_id, joints_->tick, m.episode_id, m.tick)) {
      // Two ahead of the joints: the newer tick is kept, the other counted stale (a copy
      // of the same tick replaces it quietly).
      const bool older =
          early_command_ && Before(m.episode_id, m.tick, early_command_->episode_id, early_command_->tick);
      const bool newer =
          early_command_ && Before(early_command_->episode_id, early_command_->tick, m.episode_id, m.tick);
      if (older || newer) ++node_.status().stale_messages;
      if (!older) early_command_ = m;
      return;
    }
    if (m.episode_id != joints_->episode_id || m.tick != joints_->tick) {
      ++node_.status().stale_messages;
      return;
    }
    // 7 entries per arm, the arms in order (the left one first).
    const int expected = robot::kSingleArmActionDim * arms();
    if (m.action_dim != expected || static_cast<int>(m.action.size()) != m.action_dim) {
      ++node_.status().rejected_actions;
      last_error_ = "action_dim " + std::to_string(m.action_dim) + ", expected " + std::to_string(expected);
      if (!lockstep_) PublishHold(m.tick);
      return;
    }
    std::vector<robot::ArmCommand> commands;
    for (int arm = 0; arm < arms(); ++arm) {
      robot::ArmAction action;
      for (int i = 0; i < robot::kSingleArmActionDim; ++i) action[i] = m.action[robot::kSingleArmActionDim * arm + i];
      const robot::ArmDriver::Result result = drivers_[arm].Command(Measured(arm), action, m.episode_id, m.tick);
      if (!result.accepted) {  // the whole command is refused: the arms move together or not at all
        ++node_.status().rejected_actions;
        last_error_ = arms() > 1 ? "arm " + std::to_string(arm) + ": " + result.error : result.error;
        if (!lockstep_) PublishHold(m.tick);
        PublishStatus();
        return;
      }
      commands.push_back(result.command);
    }
    ik_position_error_m_ = ik_orientation_error_rad_ = 0.0;
    for (int arm = 0; arm < arms(); ++arm) {
      ik_position_error_m_ = std::max(ik_position_error_m_, commands[arm].ik.position_error_m);
      ik_orientation_error_rad_ = std::max(ik_orientation_error_rad_, commands[arm].ik.orientation_error_rad);
      finger_target_m_[arm] = commands[arm].finger_opening_m;
    }
    Publish(m.tick, commands, false);
  }

  void PublishHold(int tick) {
    std::vector<robot::ArmCommand> holds;
    for (int arm = 0; arm < arms(); ++arm) holds.push_back(drivers_[arm].Hold(Measured(arm), finger_target_m_[arm]));
    Publish(tick, holds, true);
  }

  void Publish(int tick, const std::vector<robot::ArmCommand>& commands, bool hold) {
    joint_command_t out{};
    out.utime = joints_->utime;
    out.episode_id = joints_->episode_id;
    out.tick = tick;
    for (const robot::ArmCommand& command : commands) {
      out.joint_target_rad.insert(out.joint_target_rad.end(), command.joints_rad.data(),
                                  command.joints_rad.data() + robot::kArmDof);
      out.finger_target_m.push_back(command.finger_opening_m);
    }
    out.num_joints = static_cast<int32_t>(out.joint_target_rad.size());
    out.num_fingers = static_cast<int32_t>(out.finger_target_m.size());
    out.hold = hold;
    node_.Publish(channels::kJointCommand, out);
    last_commanded_tick_ = tick;
  }

  void PublishStatus() {
    robot::ArmDriverCounters c;  // summed over the arms
    for (const robot::ArmDriver& driver : drivers_) {
      const robot::ArmDriverCounters& d = driver.counters();
      c.accepted += d.accepted;
      c.rejected_non_finite += d.rejected_non_finite;
      c.rejected_out_of_range += d.rejected_out_of_range;
      c.clamped_joint_limits += d.clamped_joint_limits;
      c.clamped_workspace += d.clamped_workspace;
      c.watchdog_holds += d.watchdog_holds;
    }
    driver_status_t status{};
    status.utime = joints_ ? joints_->utime : 0;
    status.episode_id = joints_ ? joints_->episode_id : -1;
    status.tick = joints_ ? joints_->tick : -1;
    status.commands_accepted = c.accepted;
    status.rejected_non_finite = c.rejected_non_finite;
    status.rejected_out_of_range = c.rejected_out_of_range;
    status.clamped_joint_limits = c.clamped_joint_limits;
    status.clamped_workspace = c.clamped_workspace;
    status.watchdog_holds = c.watchdog_holds;
    status.holding = false;
    status.ik_position_error_m = ik_position_error_m_;
    status.ik_orientation_error_rad = ik_orientation_error_rad_;
    status.last_error = last_error_;
    node_.Publish(channels::kDriverStatus, status);
    last_status_s_ = MonotonicS();
  }

  LcmNode& node_;
  bool lockstep_;
  double watchdog_s_;
  const robot::ArmModel& model_;
  robot::ArmDriverConfig config_;
  std::vector<robot::ArmDriver> drivers_;
  std::optional<arm_joints_t> joints_;
  std::optional<arm_command_t> early_command_;  // for a tick whose joints have not come yet
  double joints_received_s_ = 0.0;
  int last_commanded_tick_ = -1;
  std::vector<double> finger_target_m_;
  double ik_position_error_m_ = 0.0, ik_orientation_error_rad_ = 0.0;
  std::string last_error_;
  double last_status_s_ = 0.0;
};

}  // namespace
}  // namespace ems::procs

int main(int argc, char** argv) {
  using namespace ems::procs;
  return ems::procs::RunMain("ems_arm_driver", [&] {
    Flags flags(argc, argv, kUsage, {"lcm-url", "lcm-buses", "name", "config"}, {"print-config"});
    const auto settings_or_none = NodeSettings<ArmDriverProcessConfig>(flags);
    if (!settings_or_none) return 0;
    const ArmDriverProcessConfig& settings = *settings_or_none;
    RequireClock(settings.clock);
    if (settings.perturbation.translation_std < 0 || settings.perturbation.rotation_std < 0) {
      throw std::invalid_argument("perturbation: translation_std and rotation_std must be >= 0");
    }
    LcmNode node(flags.Get("name", "arm_driver"), flags.Get("lcm-url", ""), flags.Get("lcm-buses", ""));
    ems::robot::ArmDriverConfig config;
    config.perturbation = settings.perturbation;
    ArmDriverProcess process(node, settings.clock == "lockstep", settings.watchdog_s, settings.robot, config);
    node.Run([&] { process.Periodic(); }, 0.005);
    return 0;
  });
}
