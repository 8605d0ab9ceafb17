#include "learning/relabel.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <Eigen/Geometry>

#include "learning/model_manifest.h"
#include "sim/task.h"
#include "sim/world.h"

namespace ems::learning {

Observation ObservationOfTick(const logger::EpisodeRecordLog& episode, const logger::TickRecord& tick) {
  Observation observation;
  observation.episode_id = episode.episode_id;
  observation.tick = tick.tick;
  for (size_t v = 0; v < tick.views_rgb.size() && v < tick.view_names.size(); ++v) {
    observation.images.push_back({tick.view_names[v], tick.image_width, tick.image_height, tick.views_rgb[v]});
  }
  robot::ArmState& r = observation.robot;
  r.ee_position_m = Eigen::Vector3d(tick.ee_position_m[0], tick.ee_position_m[1], tick.ee_position_m[2]);
  r.ee_axis_angle_rad =
      Eigen::Vector3d(tick.ee_axis_angle_rad[0], tick.ee_axis_angle_rad[1], tick.ee_axis_angle_rad[2]);
  const double angle = r.ee_axis_angle_rad.norm();
  r.ee_orientation = angle > 1e-12 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, r.ee_axis_angle_rad / angle))
                                   : Eigen::Quaterniond::Identity();
  r.finger_left_m = tick.gripper_fingers_m[0];
  r.finger_right_m = tick.gripper_fingers_m[1];
  for (int i = 0; i < robot::kArmDof; ++i) r.joints_rad[i] = tick.joint_position_rad[i];
  observation.sim_qpos = tick.sim_qpos;
  observation.sim_qvel = tick.sim_qvel;
  return observation;
}

EpisodeInfo EpisodeInfoOf(const logger::EpisodeRecordLog& episode) {
  EpisodeInfo info;
  info.episode_id = episode.episode_id;
  info.suite = episode.suite;
  info.task_name = episode.task;
  info.instruction = episode.instruction;
  info.seed = static_cast<uint64_t>(episode.seed);
  info.max_steps = episode.max_steps;
  return info;
}

RelabelStats RelabelEpisode(logger::EpisodeRecordLog& episode, Policy& teacher) {
  RelabelStats stats;
  teacher.StartEpisode(EpisodeInfoOf(episode));
  double change_sum = 0;
  for (logger::TickRecord& tick : episode.ticks) {
    if (tick.num_arms() != 1) {  // DAgger relabels one arm's actions
      throw std::invalid_argument("episode " + std::to_string(episode.episode_id) + " has " +
                                  std::to_string(tick.num_arms()) + " arms; relabelling is for one arm");
    }
    if (teacher.needs_sim_state() && tick.sim_qpos.empty()) {
      throw std::invalid_argument("episode " + std::to_string(episode.episode_id) + " tick " +
                                  std::to_string(tick.tick) + " has no SIM_STATE, which the teacher " +
                                  teacher.description() + " needs");
    }
    if (teacher.needs_images() && tick.views_rgb.empty()) {
      throw std::invalid_argument("episode " + std::to_string(episode.episode_id) + " tick " +
                                  std::to_string(tick.tick) + " has no camera views (log recorded with " +
                                  "log.cameras=false?), which the teacher " + teacher.description() + " needs");
    }
    const ActionChunk chunk = teacher.Infer(ObservationOfTick(episode, tick));
    if (chunk.action_dim != 7 || chunk.num_actions() < 1) {
      throw std::invalid_argument("teacher " + teacher.description() + " answered a chunk of " +
                                  std::to_string(chunk.action_dim) + "-D actions, expected 7-D");
    }
    bool changed = false;
    for (int i = 0; i < 7; ++i) {
      const float label = chunk.Row(0)[i];
      const double difference = std::abs(static_cast<double>(label) - tick.action[i]);
      change_sum += difference;
      changed = changed || difference > 1e-6;
      tick.action[i] = label;
    }
    stats.changed += changed;
    ++stats.ticks;
  }
  stats.mean_abs_change = stats.ticks ? change_sum / (7.0 * stats.ticks) : 0.0;
  return stats;
}

struct GoalPositionLabeler::Worlds {
  std::map<std::string, std::unique_ptr<sim::World>> by_task;
};

GoalPositionLabeler::GoalPositionLabeler() : worlds_(std::make_unique<Worlds>()) {}
GoalPositionLabeler::~GoalPositionLabeler() = default;

std::vector<logger::ObsSeries> GoalPositionLabeler::Series(const logger::EpisodeRecordLog& episode) {
  for (const logger::TickRecord& tick : episode.ticks) {
    if (tick.sim_qpos.empty()) return {};
  }
  std::unique_ptr<sim::World>& world = worlds_->by_task[episode.task];
  if (!world) world = std::make_unique<sim::World>(sim::FindTask(episode.task));
  if (world->task().goals.empty()) throw std::invalid_argument("task " + episode.task + " has no goal");
  logger::ObsSeries object{"goal_object_pos", 3, {}}, destination{"goal_destination_pos", 3, {}};
  for (const logger::TickRecord& tick : episode.ticks) {
    world->SetState(tick.sim_qpos, tick.sim_qvel, tick.tick);
    // A long task's labels follow the goal it is at; a fixture's, its handle.
    const sim::Goal& goal = world->CurrentGoal();
    const Eigen::Vector3d o = world->GoalObjectPosition(goal), d = world->GoalDestinationPosition(goal);
    object.values.insert(object.values.end(), o.data(), o.data() + 3);
    destination.values.insert(destination.values.end(), d.data(), d.data() + 3);
  }
  return {object, destination};
}

std::unique_ptr<Policy> MakeTeacher(const std::string& teacher, uint64_t expert_seed_offset) {
  PolicyConfig config;
  if (teacher == "expert") {
    config.kind = "expert";
    config.noise_seed_offset = expert_seed_offset;
    // The logged states were produced by another policy's actions: the planner's phase
    // comes from the world at every tick (on the expert's own log this changes nothing).
    config.resync_every_inference = true;
    return MakePolicy(config);
  }
  if (!std::filesystem::exists(std::filesystem::path(teacher) / "manifest.json")) {
    throw std::invalid_argument("--teacher " + teacher + ": expected 'expert' or a model folder with manifest.json");
  }
  const ModelManifest manifest = ReadManifest(teacher);
  config.kind = manifest.kind;
  config.model_path = teacher;
  config.executable_actions = manifest.executable;
  config.redundant_actions = 0;
  return MakePolicy(config);
}

}  // namespace ems::learning
