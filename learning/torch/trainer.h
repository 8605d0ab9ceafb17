#pragma once

#include <string>

namespace ems::learning {

struct TrainConfig {
  std::string system = "s2";  // s2 (chunked transformer) or s1 (single-step CNN)
  std::string data_path;      // robomimic-layout HDF5 (ems dataset build)
  std::string out_dir;        // checkpoints, model.pt, manifest.json, provenance.json
  int epochs = 20;
  int batch_size = 64;
  double learning_rate = 3e-4;
  double weight_decay = 1e-4;
  int image_size = 48;  // views are resized to this for the models
  int executable = 5;   // S2: actions executed per chunk (chunk = executable + redundant)
  int redundant = 1;
  int max_demos = -1;                // -1: all
  double validation_fraction = 0.1;  // every k-th demo is held out
  int threads = 2;                   // torch intra-op threads
  unsigned long seed = 1;
  bool resume = false;
  std::string init_dir;                  // fine-tuning: start from this model folder's weights and normalisation
  std::string lr_schedule = "constant";  // constant, cosine (per epoch, over this run's `epochs`), or
                                         // warmup-cosine (per step: linear warm-up, then cosine to 0)
  int warmup_steps = 500;                // warmup-cosine: optimiser steps of the linear warm-up
  int predicted = 0;                     // S2: actions predicted per chunk (0: executable + redundant); the
                                         // ones past executable + redundant are training targets only
  bool read_queue = false;               // with target_shift S: the model also reads the S actions after its
                                         // observation (the queue's, at run time; manifest queued_inputs)
  int target_shift = 0;                  // each sample's targets are the actions from this many ticks after its
                                         // observation (manifest action_lead: for prefetching fusers)
  bool film = false;                     // S2: the instruction modulates the conv stem (FiLM)
  int patch = 8;                         // S2: image patch side in px (tokens per view: (image_size / patch)^2)
  int keypoints = 0;                     // S2: > 0 adds a keypoint token per view (S2Config::keypoints);
                                         // S1 and S2's keypoint-cnn encoder: the CNN's keypoints (0: 32)
  std::string encoder = "patches";       // S2: patches or keypoint-cnn (S2Config::encoder)
  int channels = 32;                     // S1, and S2's keypoint-cnn encoder: the CNN's first conv width
  int width = 128;                       // S2: token width (S2Config::width)
  int layers = 3;                        // S2: transformer layers (S2Config::layers)
  // S2 architecture as an ACT-style fast system: the policy executes one action per
  // tick, the temporal ensemble (decay 0.01) of the predicted chunks that cover it.
  bool ensemble = false;
  std::string augmentation = "batch";  // batch: one random shift per batch; sample: one per sample and view
  bool normalise_loss = false;         // weight each motion entry's L1 by 1 / its std in the training actions
  double aux_weight = 0;               // > 0: also predict the goal object's and destination's offsets from the
                                       // gripper (obs/goal_*_pos, privileged, training only), L1 in std units
  std::string command_line;            // recorded in provenance.json
  std::string revision;                // git revision, recorded in provenance.json
};

// The defaults of one system's training: the struct's (System 2), or for s1 30 epochs
// at learning rate 1e-3 (the small CNN trains faster per epoch and likes a larger rate).
inline TrainConfig TrainDefaults(const std::string& system) {
  TrainConfig config;
  config.system = system;
  if (system == "s1") {
    config.epochs = 30;
    config.learning_rate = 1e-3;
  }
  return config;
}

struct TrainResult {
  double train_loss = 0;
  double validation_loss = 0;
  int epochs_done = 0;
  double samples_per_s = 0;
  double wall_s = 0;
  double goal_object_error_m = -1;  // aux_weight > 0: mean validation error of the goal object's position
};

// The learning rate of `epoch` (0-based): the base rate, or with "cosine"
// base * (1 + cos(pi * epoch / epochs)) / 2, so the first epoch runs at the base rate.
// Throws std::invalid_argument for an unknown schedule.
double ScheduledLearningRate(const TrainConfig& config, int epoch);

// The learning rate of optimiser step `step` (0-based) of `total_steps`: for
// warmup-cosine base * min(1, (step + 1) / warmup_steps) * (1 + cos(pi * step / total_steps)) / 2;
// for the per-epoch schedules, ScheduledLearningRate of the step's epoch.
double StepLearningRate(const TrainConfig& config, long long step, long long total_steps, int epoch);

// Trains one system by behaviour cloning (L1 on the action chunk), with a progress
// bar on stderr, validation loss per epoch, a checkpoint after every epoch (resumable),
// and at the end model.pt (best validation), manifest.json and provenance.json.
// Throws std::invalid_argument / std::runtime_error naming the bad input.
TrainResult Train(const TrainConfig& config);

}  // namespace ems::learning
