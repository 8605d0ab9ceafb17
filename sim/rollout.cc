#include "sim/rollout.h"

namespace ems::sim {

EpisodeOutcome RunExpertEpisode(World& world, ExpertPolicy& expert, const robot::OscPoseController& controller,
                                uint64_t seed) {
  world.Reset(seed);
  expert.Reset(world, seed);
  EpisodeOutcome outcome{world.task().name, seed, false, 0};
  while (!world.TimedOut()) {
    const robot::ArmAction action = expert.Act(world);
    const robot::ArmCommand command = controller.Command(world.ArmJoints(), action);
    world.Step({command.joints_rad, command.finger_opening_m});
    if (world.Succeeded()) {
      outcome.success = true;
      break;
    }
  }
  outcome.steps = world.tick();
  return outcome;
}

}  // namespace ems::sim
