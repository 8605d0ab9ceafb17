#include "learning/torch/trainer.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "learning/observation_features.h"
#include "learning/provenance.h"
#include "learning/torch/models.h"
#include "learning/model_manifest.h"
#include "logger/hdf5_dataset.h"

namespace ems::learning {

namespace {

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

std::string Duration(double seconds) {
  char text[32];
  const int s = static_cast<int>(seconds);
  std::snprintf(text, sizeof(text), "%dm%02ds", s / 60, s % 60);
  return text;
}

// Everything of the dataset as tensors.
struct Tensors {
  torch::Tensor images;   // (N, V, S, S, 3) uint8
  torch::Tensor proprio;  // (N, P) float, normalised
  torch::Tensor tokens;   // (N, L) int64
  torch::Tensor targets;  // (N, C) int64: sample index of each chunk action (clamped to the demo)
  torch::Tensor mask;     // (N, C) float: 1 inside the demo
  torch::Tensor actions;  // (N, 7 x arms) float
  torch::Tensor aux;      // (N, 6) float, normalised: goal object and destination minus the gripper (aux loss)
};

// Every view of every sample shifted on its own by up to `pad` px (replicate padding, then
// a crop): each sample of a batch sees a different framing, as robomimic's crops do.
torch::Tensor ShiftEachView(const torch::Tensor& images, int64_t pad) {
  const int64_t b = images.size(0), v = images.size(1), s = images.size(3);
  const torch::Tensor flat =
      torch::nn::functional::pad(images.reshape({b * v, 3, s, s}),
                                 torch::nn::functional::PadFuncOptions({pad, pad, pad, pad}).mode(torch::kReplicate));
  const torch::Tensor shifts = torch::randint(0, 2 * pad + 1, {b * v, 2}, torch::kLong);
  const auto shift = shifts.accessor<int64_t, 2>();
  std::vector<torch::Tensor> crops;
  crops.reserve(static_cast<size_t>(b * v));
  for (int64_t i = 0; i < b * v; ++i) {
    crops.push_back(flat[i].slice(1, shift[i][0], shift[i][0] + s).slice(2, shift[i][1], shift[i][1] + s));
  }
  return torch::stack(crops).reshape({b, v, 3, s, s});
}

torch::Tensor Batch(const Tensors& data, const torch::Tensor& index, bool augment, torch::Tensor* proprio,
                    torch::Tensor* tokens, torch::Tensor* target, torch::Tensor* mask, bool per_sample = false,
                    torch::Tensor* aux = nullptr) {
  torch::Tensor images = data.images.index_select(0, index).permute({0, 1, 4, 2, 3}).to(torch::kFloat) / 255.0;
  if (augment && per_sample) {
    images = ShiftEachView(images, std::max<int64_t>(2, images.size(3) / 12));
  } else if (augment) {
    // A random shift of up to 4 px (replicate padding, then a crop), one per batch:
    // per-sample crops cost more than the model on 2 cores.
    const int64_t b = images.size(0), v = images.size(1), s = images.size(3);
    torch::Tensor flat = images.reshape({b * v, 3, s, s});
    flat =
        torch::nn::functional::pad(flat, torch::nn::functional::PadFuncOptions({4, 4, 4, 4}).mode(torch::kReplicate));
    const torch::Tensor shift = torch::randint(0, 9, {2}, torch::kLong);
    const int64_t dy = shift[0].item<int64_t>(), dx = shift[1].item<int64_t>();
    images = flat.slice(2, dy, dy + s).slice(3, dx, dx + s).reshape({b, v, 3, s, s});
  }
  *proprio = data.proprio.index_select(0, index);
  *tokens = data.tokens.index_select(0, index);
  const torch::Tensor chunk_index = data.targets.index_select(0, index);  // (B, C)
  *target = data.actions.index_select(0, chunk_index.reshape({-1})).reshape({index.size(0), -1, data.actions.size(1)});
  *mask = data.mask.index_select(0, index);
  if (aux != nullptr && data.aux.defined()) *aux = data.aux.index_select(0, index);
  return images;
}

// The training data in provenance.json: the file (path, hash, size), or with several
// files each of them, and the demos and samples of all together.
nlohmann::json DataProvenance(const std::vector<std::string>& files, const logger::TrainingDemos& demos) {
  nlohmann::json data = files.size() == 1 ? FileProvenance(files[0]) : nlohmann::json::object();
  if (files.size() > 1) {
    data["files"] = nlohmann::json::array();
    for (const std::string& file : files) data["files"].push_back(FileProvenance(file));
  }
  data["demos"] = demos.demo_start.size();
  data["samples"] = demos.samples();
  return data;
}

torch::Tensor MaskedL1(const torch::Tensor& predicted, const torch::Tensor& target, const torch::Tensor& mask) {
  const torch::Tensor per_action = (predicted - target).abs().mean(2);  // (B, C)
  return (per_action * mask).sum() / mask.sum().clamp_min(1.0);
}

// The training objective: L1 on the six motion entries, binary cross-entropy on the
// gripper's "closed" logit (an L1 fit of a +-1 target collapses to its median).
// `motion_weight` (6) weights each motion entry's L1 (ones: the plain mean).
// Several arms' actions (B, C, 7 x arms) count as C x arms actions of 7.
torch::Tensor TrainingLoss(const torch::Tensor& raw, const torch::Tensor& target, const torch::Tensor& mask,
                           const torch::Tensor& motion_weight) {
  const int64_t arms = raw.size(2) / 7;
  if (arms > 1) {
    const int64_t batch = raw.size(0);
    return TrainingLoss(raw.reshape({batch, -1, 7}), target.reshape({batch, -1, 7}), mask.repeat_interleave(arms, 1),
                        motion_weight);
  }
  const torch::Tensor motion =
      ((torch::tanh(raw.slice(2, 0, 6)) - target.slice(2, 0, 6)).abs() * motion_weight).mean(2);
  const torch::Tensor closed = (target.select(2, 6) > 0).to(torch::kFloat);
  const torch::Tensor gripper =
      torch::binary_cross_entropy_with_logits(raw.select(2, 6), closed, {}, {}, at::Reduction::None);  // (B, C)
  return ((motion + gripper / 7.0) * mask).sum() / mask.sum().clamp_min(1.0);
}

void SaveModule(torch::nn::Module& module, const std::string& path) {
  torch::serialize::OutputArchive archive;
  module.save(archive);
  archive.save_to(path);
}

std::string Joined(const std::vector<std::string>& words) {
  std::string joined;
  for (const std::string& word : words) joined += (joined.empty() ? "" : ", ") + word;
  return joined;
}

// The manifest of the model a fine-tuning starts from; it must be the model this
// training builds (system, sizes, architecture, views), or the weights do not fit.
// What may differ: the auxiliary head and keypoint tokens (a branch either side may
// lack), the executed share of a chunk (a slot's setting), and, handled by
// LoadMatching, the chunk (its chunk-sized weights extended) and the vocabulary.
ModelManifest InitialModel(const std::string& init_dir, const ModelManifest& wanted) {
  const ModelManifest init = ReadManifest(init_dir);
  const auto mismatch = [&](const std::string& field, const std::string& have, const std::string& want) {
    throw std::invalid_argument("--init " + init_dir + ": its " + field + " is " + have + ", this training builds " +
                                want);
  };
  if (init.kind != "ems-model") mismatch("kind", init.kind, "ems-model");
  if (init.system != wanted.system) mismatch("system", init.system, wanted.system);
  if (init.image_size != wanted.image_size) {
    mismatch("image_size", std::to_string(init.image_size), std::to_string(wanted.image_size));
  }
  // The executed share of a chunk is a slot's setting, not the weights': a bundled
  // System 2 (executable 5) starts a training as well as the model it came from.
  // The auxiliary head is a training-time extra, and keypoint tokens are a branch a
  // fine-tune may add: a model with or without either starts the other.
  // The vocabulary may differ too (a model of one suite starting another's): its word
  // embedding is remapped word by word (LoadMatching).
  const auto architecture = [&](nlohmann::json config) {
    // Configs written before a key existed mean its default.
    if (wanted.system == "s2") config = ToJson(S2ConfigFromJson(config));
    config.erase("aux_dim");
    config.erase("keypoints");
    config.erase("chunk");
    if (config.contains("inputs")) config["inputs"].erase("vocabulary_size");
    // A fine-tuning may add the queued-action inputs (their weights start at zero).
    if (config.contains("inputs") && init.queued_inputs == 0 && wanted.queued_inputs > 0) {
      config["inputs"].erase("proprio_dim");
    }
    return config;
  };
  if (init.queued_inputs != 0 && init.queued_inputs != wanted.queued_inputs) {
    mismatch("queued_inputs", std::to_string(init.queued_inputs), std::to_string(wanted.queued_inputs));
  }
  if (architecture(init.model_config) != architecture(wanted.model_config)) {
    mismatch("model_config", init.model_config.dump(), wanted.model_config.dump());
  }
  if (init.views != wanted.views) mismatch("views", Joined(init.views), Joined(wanted.views) + " (the data's)");
  const size_t proprio_dim = init.model_config.at("inputs").value("proprio_dim", kProprioDim);
  if (init.proprio_mean.size() != proprio_dim || init.proprio_std.size() != proprio_dim) {
    mismatch("proprio normalisation", std::to_string(init.proprio_mean.size()) + " entries",
             std::to_string(proprio_dim));
  }
  return init;
}

// Copies `from` into `to`, whose leading dimension holds `to_chunk` blocks where `from`
// holds `from_chunk` (one block per predicted action: a row of query tokens, or a head's
// action_dim outputs): the common blocks are copied, extra ones repeat the last saved
// action. False when the shapes are not such a pair.
bool CopyChunkBlocks(const torch::Tensor& from, torch::Tensor& to, int from_chunk, int to_chunk) {
  if (from_chunk == to_chunk || from.dim() != to.dim() || from.dim() == 0) return false;
  for (int64_t d = 1; d < from.dim(); ++d) {
    if (from.size(d) != to.size(d)) return false;
  }
  if (from.size(0) % from_chunk != 0) return false;
  const int64_t block = from.size(0) / from_chunk;
  if (to.size(0) != block * to_chunk) return false;
  const int common = std::min(from_chunk, to_chunk);
  to.slice(0, 0, common * block).copy_(from.slice(0, 0, common * block));
  const torch::Tensor last = from.slice(0, (from_chunk - 1) * block, from_chunk * block);
  for (int c = common; c < to_chunk; ++c) to.slice(0, c * block, (c + 1) * block).copy_(last);
  return true;
}

// Copies a word embedding learnt on `from_words` into one for `to_words` (rows 0 and 1
// are padding and unknown, row 2 + i is word i): a word both know keeps its row, a word
// only `to_words` has starts as the unknown word's row, which is what the saved model
// made of it. So the remapped model answers every instruction as the saved one did.
void RemapWordRows(const torch::Tensor& from, torch::Tensor& to, const std::vector<std::string>& from_words,
                   const std::vector<std::string>& to_words) {
  if (from.dim() != 2 || to.dim() != 2 || from.size(1) != to.size(1) ||
      from.size(0) != static_cast<int64_t>(from_words.size()) + 2 ||
      to.size(0) != static_cast<int64_t>(to_words.size()) + 2) {
    throw std::invalid_argument("the word embedding does not match its vocabulary");
  }
  to.slice(0, 0, 2).copy_(from.slice(0, 0, 2));
  for (size_t i = 0; i < to_words.size(); ++i) {
    const auto found = std::find(from_words.begin(), from_words.end(), to_words[i]);
    const int64_t row = found == from_words.end() ? 1 : 2 + (found - from_words.begin());
    to[2 + static_cast<int64_t>(i)].copy_(from[row]);
  }
}

// A layer that reads the proprio features, widened by the queued-action inputs after
// them: the saved columns are copied, the new ones are zero. False unless `to` is
// `from` with more input columns (the last dimension of a 2-D weight).
bool ExtendInputColumns(const torch::Tensor& from, torch::Tensor& to) {
  if (from.dim() != 2 || to.dim() != 2 || from.size(0) != to.size(0) || from.size(1) >= to.size(1)) return false;
  to.zero_();
  to.slice(1, 0, from.size(1)).copy_(from);
  return true;
}

bool IsWordEmbedding(const std::string& key) {
  const std::string suffix = "word.weight";
  return key.size() >= suffix.size() && key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0 &&
         (key.size() == suffix.size() || key[key.size() - suffix.size() - 1] == '.');
}

// Loads the weights at `path`, saved by the model of `init` (its model_config and
// vocabulary), into `model` of `vocabulary`: every saved parameter and buffer must exist
// in `model` with the same shape, or, when the chunk differs, with the chunk's blocks
// (CopyChunkBlocks), or be the word embedding of another vocabulary (RemapWordRows);
// parameters only `model` has (an auxiliary head a fine-tuning adds) keep their
// initialisation.
void LoadMatching(ChunkModel& model, const std::string& system, const ModelManifest& init,
                  const std::vector<std::string>& vocabulary, const std::string& path, int chunk, int queued_inputs) {
  const nlohmann::json& saved_config = init.model_config;
  std::unique_ptr<ChunkModel> saved = MakeChunkModel(system, saved_config);
  torch::serialize::InputArchive archive;
  archive.load_from(path);
  saved->module().load(archive);
  torch::NoGradGuard no_grad;
  const int saved_chunk = saved_config.at("chunk").get<int>();
  const bool extends_inputs = init.queued_inputs == 0 && queued_inputs > 0;
  const auto copy_all = [&](const auto& from, auto to) {
    for (const auto& item : from) {
      torch::Tensor* target = to.find(item.key());
      if (target != nullptr && init.vocabulary != vocabulary && IsWordEmbedding(item.key())) {
        RemapWordRows(item.value(), *target, init.vocabulary, vocabulary);
      } else if (target != nullptr && target->sizes().equals(item.value().sizes())) {
        target->copy_(item.value());
      } else if (target != nullptr && extends_inputs && ExtendInputColumns(item.value(), *target)) {
        // the queued-action inputs' columns start at zero: the model answers as the saved one
      } else if (target == nullptr || !CopyChunkBlocks(item.value(), *target, saved_chunk, chunk)) {
        throw std::invalid_argument(path + ": its " + item.key() + " does not fit the model this training builds");
      }
    }
  };
  copy_all(saved->module().named_parameters(true), model.module().named_parameters(true));
  copy_all(saved->module().named_buffers(true), model.module().named_buffers(true));
}

}  // namespace

double ScheduledLearningRate(const TrainConfig& config, int epoch) {
  if (config.lr_schedule == "constant" || config.lr_schedule == "warmup-cosine") return config.learning_rate;
  if (config.lr_schedule == "cosine") {
    return config.learning_rate * 0.5 * (1.0 + std::cos(M_PI * epoch / std::max(1, config.epochs)));
  }
  throw std::invalid_argument("lr_schedule must be constant, cosine or warmup-cosine, not " + config.lr_schedule);
}

double StepLearningRate(const TrainConfig& config, long long step, long long total_steps, int epoch) {
  if (config.lr_schedule != "warmup-cosine") return ScheduledLearningRate(config, epoch);
  const double warmup = std::min(1.0, static_cast<double>(step + 1) / std::max(1, config.warmup_steps));
  const double progress = std::min(1.0, static_cast<double>(step) / std::max(1LL, total_steps));
  return config.learning_rate * warmup * 0.5 * (1.0 + std::cos(M_PI * progress));
}

namespace {

// --data A.h5,B.h5: several files as one dataset.
std::vector<std::string> DataFiles(const std::string& data_path) {
  std::vector<std::string> files;
  std::stringstream list(data_path);
  for (std::string file; std::getline(list, file, ',');) {
    if (!file.empty()) files.push_back(file);
  }
  return files;
}

// The settings that can only be checked against the data, and those that need no data.
void CheckSettings(const TrainConfig& config, const logger::TrainingDemos& demos) {
  if (config.aux_weight < 0) throw std::invalid_argument("aux_weight must be >= 0");
  if (config.aux_weight > 0 && demos.goal_positions.size() != demos.samples() * 6) {
    throw std::invalid_argument(
        "--aux-weight needs obs/goal_object_pos and obs/goal_destination_pos in every demo of " + config.data_path +
        " (ems dataset build writes them from logs with SIM_STATE)");
  }
  if (config.augmentation != "batch" && config.augmentation != "sample") {
    throw std::invalid_argument("augmentation must be batch or sample, not " + config.augmentation);
  }
  if (config.ensemble && (config.system != "s2" || config.predicted < 2)) {
    throw std::invalid_argument("ensemble is for s2 with predicted >= 2 (s1 with predicted > 1 ensembles already)");
  }
  if (config.width < 8 || config.width % S2Config().heads != 0 || config.layers < 1) {
    throw std::invalid_argument("width must be a multiple of " + std::to_string(S2Config().heads) +
                                " (the attention heads), at least 8, and layers >= 1");
  }
  if (config.read_queue && config.target_shift < 1) {
    throw std::invalid_argument("read_queue needs a target_shift >= 1 (the queued actions are those of the shift)");
  }
  if (config.target_shift < 0 || config.target_shift > kMaxActionLead) {
    throw std::invalid_argument("target_shift must be in 0.." + std::to_string(kMaxActionLead) + " ticks");
  }
  if (config.system == "s2" && config.predicted != 0 && config.predicted < config.executable + config.redundant) {
    throw std::invalid_argument("predicted (" + std::to_string(config.predicted) +
                                ") must be at least executable + redundant (" +
                                std::to_string(config.executable + config.redundant) + ")");
  }
}

// The actions the model predicts per sample. S1 executes one action per tick; with
// --predicted k it learns k and its policy executes the temporal ensemble of the
// overlapping predictions.
int PredictedChunk(const TrainConfig& config) {
  if (config.system != "s2") return std::max(1, config.predicted);
  return config.predicted > 0 ? config.predicted : config.executable + config.redundant;
}

// The queued actions the model reads (manifest queued_inputs): those of its shift.
int QueuedInputs(const TrainConfig& config) { return config.read_queue ? config.target_shift : 0; }

// The model's manifest and architecture (model_config), before any normalisation.
// Its inputs and outputs follow the data: its views, and 11 proprio features and 7
// action entries per arm.
ModelManifest NewManifest(const TrainConfig& config, int chunk, const logger::TrainingDemos& demos) {
  if (demos.view_names.empty()) throw std::invalid_argument(config.data_path + " has no camera views");
  const std::vector<std::string> vocabulary = SuiteVocabulary(demos.tasks);
  ModelManifest manifest;
  manifest.views.clear();
  for (const std::string& view : demos.view_names) manifest.views.push_back(view.substr(0, view.size() - 4));
  manifest.system = config.system;
  manifest.image_size = config.image_size;
  manifest.chunk = chunk;
  manifest.executable = config.system == "s2" && !config.ensemble ? config.executable : 1;
  manifest.vocabulary = vocabulary;
  manifest.action_dim = 7 * demos.num_arms;
  manifest.action_lead = config.target_shift;
  manifest.queued_inputs = QueuedInputs(config);
  ModelInputs inputs;
  inputs.image_size = config.image_size;
  inputs.vocabulary_size = static_cast<int>(vocabulary.size()) + 2;
  inputs.max_tokens = manifest.max_tokens;
  inputs.num_views = static_cast<int>(demos.view_names.size());
  inputs.proprio_dim = (kProprioDim + 7 * manifest.queued_inputs) * demos.num_arms;
  inputs.action_dim = 7 * demos.num_arms;
  const int aux_dim = config.aux_weight > 0 ? 6 : 0;  // goal object and destination, xyz each
  if (config.system == "s2") {
    S2Config s2;
    s2.inputs = inputs;
    s2.chunk = chunk;
    s2.film = config.film;
    s2.patch = config.patch;
    s2.aux_dim = aux_dim;
    s2.keypoints = config.keypoints;
    s2.encoder = config.encoder;
    s2.cnn_channels = config.channels;
    s2.width = config.width;
    s2.layers = config.layers;
    if (s2.encoder == "keypoint-cnn" && s2.keypoints == 0) s2.keypoints = 32;
    manifest.model_config = ToJson(s2);
    if (config.ensemble && chunk > 1) manifest.temporal_ensemble_decay = 0.01;  // ACT's exp(-0.01 i)
  } else {
    S1Config s1;
    s1.inputs = inputs;
    s1.chunk = chunk;
    s1.film = config.film;
    s1.aux_dim = aux_dim;
    s1.channels = config.channels;
    if (config.keypoints > 0) s1.keypoints = config.keypoints;
    manifest.model_config = ToJson(s1);
    if (chunk > 1) manifest.temporal_ensemble_decay = 0.01;  // ACT's exp(-0.01 i)
  }
  return manifest;
}

// Where a training starts: afresh, from its own checkpoint (--resume with progress.json),
// or from another model's weights (--init, at the start only).
struct StartPoint {
  bool resuming = false, fine_tuning = false;
  nlohmann::json progress = nlohmann::json::object();  // progress.json of a resumed run
  nlohmann::json initialised_from;                     // {model, weights_fnv1a64} of --init
  ModelManifest init;                                  // --init's manifest
};

StartPoint FindStartPoint(const TrainConfig& config, const ModelManifest& manifest) {
  StartPoint start;
  const std::string progress_file = config.out_dir + "/progress.json";
  start.resuming = config.resume && std::filesystem::exists(progress_file);
  if (start.resuming) start.progress = nlohmann::json::parse(std::ifstream(progress_file));
  // A resumed run continues from its checkpoint, so --init only matters at the start.
  start.fine_tuning = !config.init_dir.empty() && !start.resuming;
  start.initialised_from = start.progress.value("initialised_from", nlohmann::json{});
  if (start.fine_tuning) {
    start.init = InitialModel(config.init_dir, manifest);
    start.initialised_from = {{"model", config.init_dir},
                              {"weights_fnv1a64", FileHash(config.init_dir + "/" + start.init.weights)}};
  }
  return start;
}

// The words the model reads. A fine-tuning keeps every word of the model it starts from
// and adds the data's, so it reads the old suite's instructions as before; a resumed run
// keeps its own (older checkpoints without one used the data's).
void ChooseVocabulary(const StartPoint& start, ModelManifest* manifest) {
  std::vector<std::string> words = manifest->vocabulary;
  if (start.progress.contains("vocabulary")) {
    words = start.progress.at("vocabulary").get<std::vector<std::string>>();
  } else if (start.fine_tuning) {
    std::set<std::string> both(words.begin(), words.end());
    both.insert(start.init.vocabulary.begin(), start.init.vocabulary.end());
    words.assign(both.begin(), both.end());
  }
  manifest->vocabulary = words;
  manifest->model_config["inputs"]["vocabulary_size"] = static_cast<int>(words.size()) + 2;
}

// The queued-action inputs of every sample (N, k x action_dim): the demo's own actions
// at ticks t .. t + k - 1 after its observation t (the last one repeated past its end),
// which a leading model's queue runs before its chunk's first action.
torch::Tensor QueuedActions(const logger::TrainingDemos& demos, int k) {
  const int64_t n = static_cast<int64_t>(demos.samples());
  const int width = 7 * demos.num_arms;
  const torch::Tensor actions = torch::from_blob(const_cast<float*>(demos.actions.data()), {n, width}, torch::kFloat);
  std::vector<int64_t> rows(static_cast<size_t>(n) * k);
  for (size_t d = 0; d < demos.demo_start.size(); ++d) {
    const int begin = demos.demo_start[d], length = demos.demo_length[d];
    for (int t = 0; t < length; ++t) {
      for (int j = 0; j < k; ++j) rows[static_cast<size_t>(begin + t) * k + j] = begin + std::min(t + j, length - 1);
    }
  }
  const torch::Tensor index = torch::from_blob(rows.data(), {n * k}, torch::kLong);
  return actions.index_select(0, index).reshape({n, k * width});
}

// Proprio features, normalised. The normalisation is fixed when a training starts: from
// the data, or from the model a fine-tuning starts from (its weights were learnt on it);
// a resumed run keeps it. Sets the manifest's statistics.
torch::Tensor NormalisedProprio(const logger::TrainingDemos& demos, const StartPoint& start, ModelManifest* manifest) {
  const int64_t n = static_cast<int64_t>(demos.samples());
  const int64_t rows = n * demos.num_arms;  // a row per arm and sample
  int64_t dim = kProprioDim * demos.num_arms;
  std::vector<float> features(static_cast<size_t>(rows) * kProprioDim);
  for (int64_t i = 0; i < rows; ++i) {
    double pos[3], ori[3], fingers[2];
    for (int k = 0; k < 3; ++k) pos[k] = demos.proprio[8 * i + k], ori[k] = demos.proprio[8 * i + 3 + k];
    fingers[0] = demos.proprio[8 * i + 6];
    fingers[1] = demos.proprio[8 * i + 7];
    const auto f = ProprioFeatures(pos, ori, fingers);
    std::copy(f.begin(), f.end(), features.begin() + i * kProprioDim);
  }
  torch::Tensor proprio = torch::from_blob(features.data(), {n, dim}, torch::kFloat).clone();
  if (manifest->queued_inputs > 0) {
    proprio = torch::cat({proprio, QueuedActions(demos, manifest->queued_inputs)}, 1);
    dim = proprio.size(1);
  }
  torch::Tensor mean = proprio.mean(0), std = proprio.std(0).clamp_min(1e-3);
  if (start.progress.contains("proprio_mean")) {
    mean = torch::tensor(start.progress.at("proprio_mean").get<std::vector<float>>(), torch::kFloat);
    std = torch::tensor(start.progress.at("proprio_std").get<std::vector<float>>(), torch::kFloat);
  } else if (start.fine_tuning) {
    // A fine-tuning that adds the queued actions keeps the model's proprio statistics
    // and takes the new inputs' from the data.
    const torch::Tensor init_mean = torch::tensor(start.init.proprio_mean, torch::kFloat);
    const torch::Tensor init_std = torch::tensor(start.init.proprio_std, torch::kFloat);
    const int64_t have = init_mean.numel();
    const bool extends = start.init.queued_inputs == 0 && manifest->queued_inputs > 0 && have < dim;
    mean = extends ? torch::cat({init_mean, mean.slice(0, have)}) : init_mean;
    std = extends ? torch::cat({init_std, std.slice(0, have)}) : init_std;
  }
  if (mean.numel() != dim || std.numel() != dim) {  // a checkpoint or model of other arms than the data's
    throw std::invalid_argument("the proprio normalisation of " +
                                std::string(start.resuming ? "the checkpoint's progress.json" : "--init") + " has " +
                                std::to_string(mean.numel()) + " entries, the data's arms need " + std::to_string(dim));
  }
  manifest->proprio_mean.assign(mean.data_ptr<float>(), mean.data_ptr<float>() + dim);
  manifest->proprio_std.assign(std.data_ptr<float>(), std.data_ptr<float>() + dim);
  return (proprio - mean) / std;
}

// The dataset as tensors (images and actions viewed in `demos`, which must outlive them),
// each sample's instruction tokens and chunk targets, and the demos split into training
// and validation samples (every holdout-th demo held out).
struct Samples {
  Tensors data;
  std::vector<int64_t> train, validation;
  torch::Tensor train_rows;         // `train` as a tensor, for the training set's statistics
  torch::Tensor aux_mean, aux_std;  // aux_weight > 0: the offsets' statistics
};

Samples IndexSamples(const TrainConfig& config, const logger::TrainingDemos& demos, const ModelManifest& manifest) {
  const int64_t n = static_cast<int64_t>(demos.samples());
  const int chunk = manifest.chunk;
  Samples samples;
  Tensors& data = samples.data;
  data.images = torch::from_blob(
      const_cast<uint8_t*>(demos.images.data()),
      {n, static_cast<int64_t>(demos.view_names.size()), config.image_size, config.image_size, 3}, torch::kUInt8);
  data.actions = torch::from_blob(const_cast<float*>(demos.actions.data()), {n, 7 * demos.num_arms}, torch::kFloat);
  data.tokens = torch::zeros({n, manifest.max_tokens}, torch::kLong);
  data.targets = torch::zeros({n, chunk}, torch::kLong);
  data.mask = torch::zeros({n, chunk}, torch::kFloat);
  const int holdout_every =
      config.validation_fraction > 0 ? std::max(2, static_cast<int>(std::lround(1.0 / config.validation_fraction))) : 0;
  for (size_t d = 0; d < demos.demo_start.size(); ++d) {
    const std::vector<int64_t> tokens = Tokenize(demos.instructions[d], manifest.vocabulary, manifest.max_tokens);
    const int begin = demos.demo_start[d], length = demos.demo_length[d];
    const bool held_out = holdout_every > 0 && static_cast<int>(d % holdout_every) == holdout_every - 1;
    for (int t = 0; t < length; ++t) {
      const int64_t i = begin + t;
      for (int k = 0; k < manifest.max_tokens; ++k) data.tokens[i][k] = tokens[k];
      for (int c = 0; c < chunk; ++c) {
        const int target = t + config.target_shift + c;  // the demo's tick this prediction is for
        data.targets[i][c] = begin + std::min(target, length - 1);
        data.mask[i][c] = target < length ? 1.0f : 0.0f;
      }
      (held_out ? samples.validation : samples.train).push_back(i);
    }
  }
  samples.train_rows =
      torch::from_blob(samples.train.data(), {static_cast<int64_t>(samples.train.size())}, torch::kLong).clone();
  return samples;
}

// Per-entry loss weights: rotations are small next to translations, so a plain mean lets
// the model learn them last (the expert's yaw corrections were a third learnt).
torch::Tensor MotionWeight(const TrainConfig& config, const Samples& samples) {
  torch::Tensor weight = torch::ones({6});
  if (!config.normalise_loss) return weight;
  const torch::Tensor spread =
      samples.data.actions.index_select(0, samples.train_rows).reshape({-1, 7}).slice(1, 0, 6).std(0).clamp_min(0.05);
  weight = 1.0 / spread;
  return weight / weight.mean();
}

// Auxiliary targets: where the goal object and its destination are, seen from the
// gripper (of two arms, the first), in units of their spread over the training samples.
void AddAuxTargets(const logger::TrainingDemos& demos, Samples* samples) {
  const int64_t n = static_cast<int64_t>(demos.samples());
  const torch::Tensor& train_rows = samples->train_rows;
  const torch::Tensor goals = torch::from_blob(const_cast<float*>(demos.goal_positions.data()), {n, 6}, torch::kFloat);
  const torch::Tensor gripper =
      torch::from_blob(const_cast<float*>(demos.proprio.data()), {n, 8 * demos.num_arms}, torch::kFloat)
          .slice(1, 0, 3)
          .repeat({1, 2});
  const torch::Tensor offsets = goals - gripper;
  samples->aux_mean = offsets.index_select(0, train_rows).mean(0);
  samples->aux_std = offsets.index_select(0, train_rows).std(0).clamp_min(0.01);
  samples->data.aux = (offsets - samples->aux_mean) / samples->aux_std;
}

// The training so far, as progress.json keeps it between runs.
struct Progress {
  int first_epoch = 0;
  double best_validation = 1e30;
  double earlier_wall_s = 0.0;
  long long earlier_samples = 0;
  std::vector<std::string> commands;  // every run of this training, resumes included
};

// A resumed run loads its checkpoint and reports the whole training, not only its own
// part; a fine-tuning loads --init's matching weights.
Progress Restore(const TrainConfig& config, const StartPoint& start, const std::vector<std::string>& vocabulary,
                 ChunkModel& model, torch::optim::AdamW& optimizer, TrainResult* result) {
  Progress restored;
  if (start.resuming) {
    const nlohmann::json& progress = start.progress;
    restored.first_epoch = progress.at("epochs_done");
    restored.best_validation = progress.at("best_validation_loss");
    result->epochs_done = restored.first_epoch;
    result->train_loss = progress.at("train_loss");
    result->validation_loss = progress.at("validation_loss");
    restored.earlier_wall_s = progress.value("wall_s", 0.0);
    restored.earlier_samples = progress.value("samples_seen", 0LL);
    if (progress.contains("commands")) restored.commands = progress.at("commands").get<std::vector<std::string>>();
    torch::serialize::InputArchive model_archive, optimizer_archive;
    model_archive.load_from(config.out_dir + "/checkpoint.pt");
    model.module().load(model_archive);
    optimizer_archive.load_from(config.out_dir + "/optimizer.pt");
    optimizer.load(optimizer_archive);
    std::fprintf(stderr, "resuming after epoch %d (best validation %.4f)\n", restored.first_epoch,
                 restored.best_validation);
  } else if (start.fine_tuning) {
    LoadMatching(model, config.system, start.init, vocabulary, config.init_dir + "/" + start.init.weights,
                 PredictedChunk(config), QueuedInputs(config));
    std::fprintf(stderr, "starting from %s (weights %s)\n", config.init_dir.c_str(),
                 start.initialised_from.at("weights_fnv1a64").get<std::string>().c_str());
  }
  restored.commands.push_back(config.command_line);
  return restored;
}

// What one epoch's training and validation give.
struct EpochLosses {
  double train = 0, validation = 0;
  int batches = 0, validation_batches = 0;
  torch::Tensor per_dimension =
      torch::zeros({7});      // mean |error| of each action entry (over the arms), first chunk action
  double goal_error_sum = 0;  // aux: metres between predicted and true goal object
};

// The model and what trains it, with the run's rates and counts.
struct Learner {
  const TrainConfig& config;
  ChunkModel& model;
  torch::optim::AdamW& optimizer;
  const Samples& samples;
  torch::Tensor motion_weight;
  long long steps_per_epoch = 0, total_steps = 0;
  long long samples_seen = 0;
  double train_start = 0;
};

void TrainEpoch(Learner& l, int epoch, std::vector<int64_t>& train_index, EpochLosses* losses) {
  const TrainConfig& config = l.config;
  l.model.module().train();
  double loss_sum = 0;
  double last_print = 0;
  for (size_t b = 0; b < train_index.size(); b += config.batch_size) {
    const size_t end = std::min(train_index.size(), b + config.batch_size);
    const torch::Tensor index =
        torch::from_blob(train_index.data() + b, {static_cast<int64_t>(end - b)}, torch::kLong).clone();
    torch::Tensor p, tokens, target, mask;
    const long long step = epoch * l.steps_per_epoch + static_cast<long long>(b / config.batch_size);
    const double learning_rate = StepLearningRate(config, step, l.total_steps, epoch);
    for (auto& group : l.optimizer.param_groups()) {
      static_cast<torch::optim::AdamWOptions&>(group.options()).lr(learning_rate);
    }
    torch::Tensor aux_target;
    const torch::Tensor images =
        Batch(l.samples.data, index, true, &p, &tokens, &target, &mask, config.augmentation == "sample", &aux_target);
    torch::Tensor aux;
    const torch::Tensor raw = l.model.RawWithAux(images, p, tokens, config.aux_weight > 0 ? &aux : nullptr);
    torch::Tensor loss = TrainingLoss(raw, target, mask, l.motion_weight);
    if (aux.defined()) loss = loss + config.aux_weight * (aux - aux_target).abs().mean();
    l.optimizer.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(l.model.module().parameters(), 1.0);
    l.optimizer.step();
    loss_sum += loss.item<double>();
    ++losses->batches;
    l.samples_seen += static_cast<long long>(end - b);
    const double now = Now();
    if (now - last_print > 0.5 || end == train_index.size()) {
      last_print = now;
      const double rate = l.samples_seen / std::max(1e-9, now - l.train_start);
      const double remaining = ((config.epochs - epoch) * static_cast<double>(train_index.size()) - end) / rate;
      const int filled = static_cast<int>(30.0 * end / train_index.size());
      std::fprintf(stderr, "\repoch %d/%d [%s%s] %3d%% loss %.4f %5.0f samples/s ETA %s   ", epoch + 1, config.epochs,
                   std::string(filled, '#').c_str(), std::string(30 - filled, ' ').c_str(),
                   static_cast<int>(100.0 * end / train_index.size()), loss_sum / losses->batches, rate,
                   Duration(remaining).c_str());
    }
  }
  losses->train = loss_sum / std::max(1, losses->batches);
}

// Validation: no augmentation, no dropout.
void Validate(Learner& l, EpochLosses* losses) {
  l.model.module().eval();
  const std::vector<int64_t>& validation = l.samples.validation;
  double validation_sum = 0;
  torch::NoGradGuard no_grad;
  for (size_t b = 0; b < validation.size(); b += 256) {
    const size_t end = std::min(validation.size(), b + 256);
    const torch::Tensor index =
        torch::from_blob(const_cast<int64_t*>(validation.data() + b), {static_cast<int64_t>(end - b)}, torch::kLong)
            .clone();
    torch::Tensor p, tokens, target, mask, aux_target;
    const torch::Tensor images = Batch(l.samples.data, index, false, &p, &tokens, &target, &mask, false, &aux_target);
    torch::Tensor aux;
    const torch::Tensor predicted =
        SquashActions(l.model.RawWithAux(images, p, tokens, l.config.aux_weight > 0 ? &aux : nullptr));
    if (aux.defined()) {
      losses->goal_error_sum +=
          ((aux - aux_target) * l.samples.aux_std).slice(1, 0, 3).norm(2, 1).mean().item<double>();
    }
    validation_sum += MaskedL1(predicted, target, mask).item<double>();
    losses->per_dimension += (predicted.select(1, 0) - target.select(1, 0)).abs().reshape({-1, 7}).mean(0);
    ++losses->validation_batches;
  }
  losses->validation = losses->validation_batches ? validation_sum / losses->validation_batches : losses->train;
  if (losses->validation_batches) losses->per_dimension /= losses->validation_batches;
}

void PrintEpoch(const TrainConfig& config, int epoch, const EpochLosses& losses, const TrainResult& result) {
  std::fprintf(stderr, "\repoch %d/%d train L1 %.4f validation L1 %.4f (per entry:", epoch + 1, config.epochs,
               result.train_loss, result.validation_loss);
  for (int k = 0; k < 7; ++k) std::fprintf(stderr, " %.3f", losses.per_dimension[k].item<double>());
  std::fprintf(stderr, ")");
  if (result.goal_object_error_m >= 0)
    std::fprintf(stderr, " goal object error %.1f cm", 100 * result.goal_object_error_m);
  std::fprintf(stderr, "%s\n", std::string(20, ' ').c_str());
}

// After every epoch: the best model, the checkpoint, the optimiser and progress.json.
void SaveEpoch(const Learner& l, int epoch, const EpochLosses& losses, const Progress& progress,
               const StartPoint& start, const ModelManifest& manifest, const TrainResult& result, double start_s) {
  const std::string& out = l.config.out_dir;
  SaveModule(l.model.module(), out + "/checkpoint.pt");
  torch::serialize::OutputArchive optimizer_archive;
  l.optimizer.save(optimizer_archive);
  optimizer_archive.save_to(out + "/optimizer.pt");
  const torch::Tensor& per_dimension = losses.per_dimension;
  std::ofstream(out + "/progress.json") << nlohmann::json{
      {"epochs_done", epoch + 1},
      {"wall_s", progress.earlier_wall_s + Now() - start_s},
      {"samples_seen", progress.earlier_samples + l.samples_seen},
      {"commands", progress.commands},
      {"best_validation_loss", progress.best_validation},
      {"initialised_from", start.initialised_from},
      {"proprio_mean", manifest.proprio_mean},
      {"proprio_std", manifest.proprio_std},
      {"vocabulary", manifest.vocabulary},
      {"train_loss", result.train_loss},
      {"validation_loss", result.validation_loss},
      {"validation_goal_object_error_m", result.goal_object_error_m},
      {"validation_l1_per_entry",
       std::vector<double>(per_dimension.data_ptr<float>(),
                           per_dimension.data_ptr<float>() +
                               7)}}.dump(2);
}

void WriteTrainingProvenance(const TrainConfig& config, const std::vector<std::string>& data_files,
                             const logger::TrainingDemos& demos, const Progress& progress, const StartPoint& start,
                             const TrainResult& result, int chunk, const torch::Tensor& motion_weight) {
  Provenance provenance;
  provenance.command = config.command_line;
  provenance.commands = progress.commands;
  provenance.revision = config.revision;
  provenance.data = DataProvenance(data_files, demos);
  provenance.seed = config.seed;
  provenance.wall_s = result.wall_s;
  provenance.metrics = {{"best_validation_l1", progress.best_validation},
                        {"final_train_l1", result.train_loss},
                        {"epochs", result.epochs_done},
                        {"samples_per_s", result.samples_per_s},
                        {"wall_s", result.wall_s},
                        {"validation_goal_object_error_m", result.goal_object_error_m}};
  provenance.initialised_from = start.initialised_from;
  provenance.trainer = {
      {"kind", config.system},
      {"system", config.system},
      {"batch_size", config.batch_size},
      {"learning_rate", config.learning_rate},
      {"lr_schedule", config.lr_schedule},
      {"warmup_steps", config.warmup_steps},
      {"image_size", config.image_size},
      {"film", config.film},
      {"predicted", chunk},
      {"target_shift", config.target_shift},
      {"read_queue", config.read_queue},
      {"normalise_loss", config.normalise_loss},
      {"aux_weight", config.aux_weight},
      {"motion_loss_weight", std::vector<float>(motion_weight.data_ptr<float>(), motion_weight.data_ptr<float>() + 6)},
      {"augmentation", config.augmentation == "sample" ? "random shift up to image_size/12 px per sample and view"
                                                       : "random shift up to 4 px per batch"}};
  WriteProvenance(config.out_dir, provenance);
}

}  // namespace

TrainResult Train(const TrainConfig& config) {
  if (config.system != "s1" && config.system != "s2") throw std::invalid_argument("system must be s1 or s2");
  if (config.epochs < 1 || config.batch_size < 1) throw std::invalid_argument("epochs and batch_size must be >= 1");
  ScheduledLearningRate(config, 0);  // an unknown schedule fails before the data is read
  torch::set_num_threads(config.threads);
  KeepTensorMemoryInHeap();
  torch::manual_seed(config.seed);
  std::mt19937_64 rng(config.seed);
  std::filesystem::create_directories(config.out_dir);
  const double start_s = Now();

  std::fprintf(stderr, "reading %s ...\n", config.data_path.c_str());
  const std::vector<std::string> data_files = DataFiles(config.data_path);
  const logger::TrainingDemos demos = logger::ReadRobomimicHdf5Files(data_files, config.image_size, config.max_demos);
  CheckSettings(config, demos);
  const int chunk = PredictedChunk(config);
  ModelManifest manifest = NewManifest(config, chunk, demos);
  const StartPoint start = FindStartPoint(config, manifest);
  ChooseVocabulary(start, &manifest);
  const torch::Tensor proprio = NormalisedProprio(demos, start, &manifest);
  Samples samples = IndexSamples(config, demos, manifest);
  samples.data.proprio = proprio;
  const torch::Tensor motion_weight = MotionWeight(config, samples);
  if (config.aux_weight > 0) AddAuxTargets(demos, &samples);
  std::fprintf(stderr, "%zu demos, %lld samples (%zu train, %zu validation), chunk %d\n", demos.demo_start.size(),
               static_cast<long long>(demos.samples()), samples.train.size(), samples.validation.size(), chunk);

  std::unique_ptr<ChunkModel> model = MakeChunkModel(config.system, manifest.model_config);
  torch::optim::AdamW optimizer(model->module().parameters(),
                                torch::optim::AdamWOptions(config.learning_rate).weight_decay(config.weight_decay));
  TrainResult result;
  Progress progress = Restore(config, start, manifest.vocabulary, *model, optimizer, &result);
  std::vector<int64_t> train_index = samples.train;  // shuffled every epoch
  Learner learner{config, *model, optimizer, samples, motion_weight};
  learner.steps_per_epoch = (static_cast<long long>(train_index.size()) + config.batch_size - 1) / config.batch_size;
  learner.total_steps = learner.steps_per_epoch * config.epochs;
  learner.train_start = Now();
  for (int epoch = progress.first_epoch; epoch < config.epochs; ++epoch) {
    std::shuffle(train_index.begin(), train_index.end(), rng);
    EpochLosses losses;
    TrainEpoch(learner, epoch, train_index, &losses);
    Validate(learner, &losses);
    result.train_loss = losses.train;
    result.validation_loss = losses.validation;
    result.epochs_done = epoch + 1;
    if (config.aux_weight > 0 && losses.validation_batches) {
      result.goal_object_error_m = losses.goal_error_sum / losses.validation_batches;
    }
    PrintEpoch(config, epoch, losses, result);
    if (result.validation_loss < progress.best_validation) {
      progress.best_validation = result.validation_loss;
      SaveModule(model->module(), config.out_dir + "/model.pt");
    }
    SaveEpoch(learner, epoch, losses, progress, start, manifest, result, start_s);
  }
  result.validation_loss = progress.best_validation;
  result.wall_s = progress.earlier_wall_s + Now() - start_s;
  if (learner.samples_seen > 0) {
    result.samples_per_s = learner.samples_seen / std::max(1e-9, Now() - learner.train_start);
  } else if (progress.earlier_wall_s > 0) {
    result.samples_per_s = progress.earlier_samples / progress.earlier_wall_s;  // nothing left to train
  }
  WriteManifest(manifest, config.out_dir + "/manifest.json");
  WriteTrainingProvenance(config, data_files, demos, progress, start, result, chunk, motion_weight);
  return result;
}

}  // namespace ems::learning
