#pragma once

#include <memory>
#include <string>
#include <vector>

#include "learning/policy.h"
#include "logger/episode_log.h"

namespace ems::learning {

// What a policy saw at one logged tick: the logged views, robot state and world state.
Observation ObservationOfTick(const logger::EpisodeRecordLog& episode, const logger::TickRecord& tick);
EpisodeInfo EpisodeInfoOf(const logger::EpisodeRecordLog& episode);

struct RelabelStats {
  long long ticks = 0;
  long long changed = 0;       // ticks whose label moved by more than 1e-6 in any entry
  double mean_abs_change = 0;  // mean |new - old| over every entry of every tick
};

// DAgger's relabelling: every tick of `episode` gets `teacher`'s action for that tick's
// observation (the first row of its chunk), in place; the states stay the learner's.
// The teacher starts the episode afresh and sees the ticks in order. Throws
// std::invalid_argument when the teacher needs what the log lacks (SIM_STATE for the
// expert, camera views for a model).
RelabelStats RelabelEpisode(logger::EpisodeRecordLog& episode, Policy& teacher);

// Privileged training targets from a logged episode's SIM_STATE: per tick, the world
// position of its task's first goal object (obs/goal_object_pos, T x 3) and of that
// goal's destination (obs/goal_destination_pos, T x 3), from the logged state replayed
// into the task's world. Models may learn to predict them from the views as an
// auxiliary loss (`ems train --aux-weight`); no policy sees them at run time. Empty when
// some tick has no SIM_STATE. Throws std::invalid_argument for an unknown task or a
// state that does not fit its world. Keeps one world per task it has seen.
class GoalPositionLabeler {
 public:
  GoalPositionLabeler();
  ~GoalPositionLabeler();
  std::vector<logger::ObsSeries> Series(const logger::EpisodeRecordLog& episode);

 private:
  struct Worlds;
  std::unique_ptr<Worlds> worlds_;
};

// The teacher named on the command line: "expert" (re-synced to the logged SIM_STATE) or
// a model folder (manifest.json; any registered model kind). `expert_seed_offset` seeds
// the expert's per-episode waypoints as a policy slot does (the fast slot's 7919 by
// default, so the expert's own fast-slot logs relabel to exactly their labels).
std::unique_ptr<Policy> MakeTeacher(const std::string& teacher,
                                    uint64_t expert_seed_offset = kFastSlotExpertSeedOffset);

}  // namespace ems::learning
