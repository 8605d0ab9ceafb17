// ems train s2|s1: Stage I (System 2 by imitation) and Stage II (System 1 from scratch).
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "learning/torch/trainer.h"
#include "procs/runtime/flags.h"

namespace {
constexpr const char* kUsage =
    R"(usage: ems train s2|s1 --data FILE.h5[,FILE.h5...] --out DIR [--epochs N] [--batch B] [--lr X]
                 [--executable N] [--redundant R] [--image-size PX] [--max-demos N]
                 [--threads T] [--seed S] [--resume] [--init MODEL_DIR]
                 [--lr-schedule constant|cosine|warmup-cosine] [--warmup-steps N]
                 [--predicted N] [--film] [--patch PX] [--keypoints K] [--augment batch|sample]
                 [--encoder patches|keypoint-cnn] [--channels C] [--width W] [--layers L] [--ensemble]
                 [--normalise-loss]
                 [--aux-weight W] [--target-shift S [--read-queue]]

Behaviour cloning with an L1 loss on the action chunk, views resized to --image-size
(default 48) with random-shift augmentation; every 10th demo is held out for the
validation loss. Several --data files, comma-separated, are one dataset (their demos
in file order), e.g. the demonstrations and a DAgger relabelling. s2: the chunked
transformer, chunk = executable + redundant (default 5 + 1); s1: the single-step CNN.
Writes DIR/checkpoint.pt + optimizer.pt + progress.json after each epoch (--resume
continues from them), DIR/model.pt (best validation), manifest.json and provenance.json.
--init starts from a trained model folder of the same system and architecture (its
weights and its proprio normalisation; a mismatch is an error) to fine-tune it.
--lr-schedule cosine decays the rate from --lr over this run's --epochs; warmup-cosine
warms up linearly over --warmup-steps optimiser steps (default 500), then decays per step.
--predicted N: s2 predicts N actions per chunk (>= executable + redundant; the rest are
extra training targets); s1 predicts N and executes one per tick, the temporal ensemble
(ACT's exp(-0.01 i)) of the overlapping predictions. --film lets the instruction
modulate the conv features (FiLM). s2 only: --patch PX sets the patch side (default 8;
16 keeps 96 px views at 6 x 6 tokens each); --keypoints K adds one token per view from K
spatial-softmax keypoints of the stem's stride-4 map (finer than the patches; --init may
add it to a model trained without). --encoder keypoint-cnn gives s2 System 1's CNN
instead of the patch stem: its image tokens are the K keypoints of each view (--keypoints,
default 32), one token each, and one summary token per view. --channels C sets that CNN's
first conv width (s1 and keypoint-cnn; default 32, then 2C, 2C, K); for s1, --keypoints K
sets its keypoints (default 32).
--width W and --layers L size s2's transformer (default 128, 3). --ensemble makes s2 an
ACT-style fast system: with --predicted N (e.g. 20, ACT's chunk) its policy executes
one action per tick, the temporal ensemble of the N-action chunks that cover the tick
(for the fast slot, executable: 1).
--augment sample shifts every view of every sample on its own (default: one shift per
batch); --normalise-loss weights each motion entry's L1 by 1 / its std in the data.
--aux-weight W (> 0) adds an auxiliary head that predicts, from the views, where the
task's goal object and its destination are relative to the gripper (the dataset's
obs/goal_object_pos and obs/goal_destination_pos, written by ems dataset build from
SIM_STATE), with weight W on its L1 in units of the data's spread. The head is a
training signal only: the policy still acts from views, proprio and instruction.
Each epoch reports the validation error of the predicted goal object position.
--target-shift S (0..20) trains each sample to predict the actions from S ticks after
its observation on (the manifest's action_lead): a model for a fuser that asks for the
next chunk while the queue still runs (prefetch_ticks), whose chunk is then aligned to
the ticks it was predicted for. --read-queue: the model also reads the S actions the
queue runs meanwhile (the demo's own at training, the fuser's FUSER_QUEUE at run time;
manifest queued_inputs), so it knows where the arm will be when its chunk starts; with
--init from a model without them, their input weights start at zero.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  return ems::procs::RunMain("ems train", [&] {
    procs::Flags flags(
        argc, argv, kUsage,
        {"data",      "out",       "epochs",     "batch",   "lr",          "executable",   "redundant", "image-size",
         "max-demos", "threads",   "seed",       "init",    "lr-schedule", "warmup-steps", "predicted", "augment",
         "patch",     "keypoints", "aux-weight", "encoder", "channels",    "width",        "layers",    "target-shift"},
        {"resume", "film", "normalise-loss", "ensemble", "read-queue"});
    if (flags.positional().size() != 1) throw std::invalid_argument("say which system: s2 or s1 (see --help)");
    const std::string system = flags.positional()[0];
    if (system != "s1" && system != "s2") throw std::invalid_argument("system must be s2 or s1");
    learning::TrainConfig config = learning::TrainDefaults(system);  // every flag's default (one home)
    config.data_path = flags.Get("data", "");
    config.out_dir = flags.Get("out", "");
    if (config.data_path.empty() || config.out_dir.empty())
      throw std::invalid_argument("--data and --out are required");
    config.epochs = flags.GetInt("epochs", config.epochs);
    config.batch_size = flags.GetInt("batch", config.batch_size);
    config.learning_rate = flags.GetDouble("lr", config.learning_rate);
    config.executable = flags.GetInt("executable", config.executable);
    config.redundant = flags.GetInt("redundant", config.redundant);
    config.image_size = flags.GetInt("image-size", config.image_size);
    config.max_demos = flags.GetInt("max-demos", config.max_demos);
    config.threads = flags.GetInt("threads", config.threads);
    config.seed = static_cast<unsigned long>(flags.GetInt64("seed", static_cast<long long>(config.seed)));
    config.resume = flags.Has("resume");
    config.init_dir = flags.Get("init", config.init_dir);
    config.lr_schedule = flags.Get("lr-schedule", config.lr_schedule);
    config.warmup_steps = flags.GetInt("warmup-steps", config.warmup_steps);
    config.predicted = flags.GetInt("predicted", config.predicted);
    config.film = flags.Has("film");
    config.patch = flags.GetInt("patch", config.patch);
    config.keypoints = flags.GetInt("keypoints", config.keypoints);
    if (config.keypoints < 0) throw std::invalid_argument("--keypoints must be >= 0");
    config.encoder = flags.Get("encoder", config.encoder);
    if (config.encoder != "patches" && config.encoder != "keypoint-cnn") {
      throw std::invalid_argument("--encoder must be patches or keypoint-cnn");
    }
    if (config.system != "s2" && flags.Has("encoder")) throw std::invalid_argument("--encoder is for s2 only");
    config.channels = flags.GetInt("channels", config.channels);
    if (config.channels <= 0) throw std::invalid_argument("--channels must be > 0");
    config.augmentation = flags.Get("augment", config.augmentation);
    config.normalise_loss = flags.Has("normalise-loss");
    config.aux_weight = flags.GetDouble("aux-weight", config.aux_weight);
    if (config.system != "s2" && flags.Has("patch")) throw std::invalid_argument("--patch is for s2 only");
    for (const char* s2_only : {"width", "layers", "ensemble"}) {
      if (config.system != "s2" && flags.Has(s2_only)) {
        throw std::invalid_argument("--" + std::string(s2_only) + " is for s2 only");
      }
    }
    config.width = flags.GetInt("width", config.width);
    config.layers = flags.GetInt("layers", config.layers);
    config.ensemble = flags.Has("ensemble");
    config.target_shift = flags.GetInt("target-shift", config.target_shift);
    config.read_queue = flags.Has("read-queue");
    // Recorded in provenance.json: the program's name, not where this machine built it.
    config.command_line = "ems train";
    for (int i = 1; i < argc; ++i) config.command_line += " " + std::string(argv[i]);
    if (const char* revision = std::getenv("EMS_REVISION")) config.revision = revision;
    const learning::TrainResult result = learning::Train(config);
    std::printf("trained %s: best validation L1 %.4f, final train L1 %.4f, %d epochs, %.0f samples/s, %.0f s\n",
                config.system.c_str(), result.validation_loss, result.train_loss, result.epochs_done,
                result.samples_per_s, result.wall_s);
    return 0;
  });
}
