#pragma once
// Offline Stage III: IQL trained on a transitions file (`ems dataset transitions`) into a
// switcher model folder, checkpointed and resumable. The driver of `ems train switcher
// --algo iql`.

#include <string>

#include "learning/rl/iql.h"

namespace ems::learning::rl {

struct IqlTraining {
  std::string data_path;  // the D4RL-style HDF5 file
  std::string out_dir;
  std::string command;  // the command line, for provenance.json
  IqlConfig config;
  long long steps = 20000;            // gradient steps in all
  long long checkpoint_every = 2000;  // steps between checkpoints
  bool resume = false;                // continue from out_dir's checkpoint (else one there is an error)
};

// Trains to `steps` and writes out_dir: checkpoint.json and checkpoint_state.json every
// checkpoint_every steps, training.csv (a row per 200 steps), then manifest.json +
// weights.json and provenance.json with what the policy does on the data's states.
// Prints progress to stdout. Throws std::invalid_argument for bad options or data.
void TrainIqlOffline(const IqlTraining& training);

}  // namespace ems::learning::rl
