#include "learning/torch/models.h"

#include <malloc.h>

#include <algorithm>
#include <climits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "learning/config_archive.h"
#include "sim/task.h"

namespace ems::learning {

namespace {

// Mean of embedded words over the non-padding tokens: (B, L) -> (B, E).
torch::Tensor PooledWords(torch::nn::Embedding& word, const torch::Tensor& tokens) {
  const torch::Tensor mask = (tokens > 0).to(torch::kFloat).unsqueeze(-1);
  return (word->forward(tokens) * mask).sum(1) / mask.sum(1).clamp_min(1.0);
}

// FiLM: `maps` (B*V, C, H, W) scaled and shifted per channel by `modulation` (B, 2C) =
// (gamma, beta) of each sample, shared by its V views: maps * (1 + gamma) + beta.
torch::Tensor Modulate(const torch::Tensor& maps, const torch::Tensor& modulation, int64_t batch, int64_t views) {
  const int64_t c = maps.size(1);
  const auto per_view = [&](const torch::Tensor& t) {
    return t.unsqueeze(1).expand({batch, views, c}).reshape({batch * views, c, 1, 1});
  };
  return maps * (1.0 + per_view(modulation.slice(1, 0, c))) + per_view(modulation.slice(1, c, 2 * c));
}

// (N, K, H, W) feature maps -> (N, 2K): the softmax-weighted mean image position of each
// channel in [-1, 1] (a spatial softmax keeps where things are, which average pooling
// throws away; pick-and-place needs little else from the image).
torch::Tensor SpatialSoftmax(const torch::Tensor& maps) {
  const int64_t n = maps.size(0), k = maps.size(1), h = maps.size(2), w = maps.size(3);
  const torch::Tensor weights = torch::softmax(maps.reshape({n, k, h * w}), -1).reshape({n, k, h, w});
  const torch::Tensor ys = torch::linspace(-1.0, 1.0, h).reshape({1, 1, h, 1});
  const torch::Tensor xs = torch::linspace(-1.0, 1.0, w).reshape({1, 1, 1, w});
  return torch::cat({(weights * xs).sum({2, 3}), (weights * ys).sum({2, 3})}, 1);
}

// The keypoint CNN of System 1 (and of System 2's "keypoint-cnn" encoder): stride 4
// overall, so a 48 px view ends as a 12 x 12 map per keypoint channel.
torch::nn::Sequential KeypointCnn(int channels, int keypoints) {
  namespace nn = torch::nn;
  const int c = channels;
  return nn::Sequential(nn::Conv2d(nn::Conv2dOptions(3, c, 5).stride(2).padding(2)), nn::ReLU(),
                        nn::Conv2d(nn::Conv2dOptions(c, 2 * c, 3).stride(1).padding(1)), nn::ReLU(),
                        nn::Conv2d(nn::Conv2dOptions(2 * c, 2 * c, 3).stride(2).padding(1)), nn::ReLU(),
                        nn::Conv2d(nn::Conv2dOptions(2 * c, keypoints, 3).stride(1).padding(1)));
}

// One FiLM generator per conv of `cnn`: language (B, E) -> (gamma, beta) of its output
// channels, zero-initialised so the modulation starts as the identity.
torch::nn::ModuleList FilmFor(torch::nn::Sequential& cnn, int language_width) {
  torch::nn::ModuleList film;
  for (size_t i = 0; i < cnn->size(); ++i) {
    if (auto* convolution = cnn->ptr(i)->as<torch::nn::Conv2d>()) {
      torch::nn::Linear modulation(language_width, 2 * convolution->options.out_channels());
      torch::nn::init::zeros_(modulation->weight);
      torch::nn::init::zeros_(modulation->bias);
      film->push_back(modulation);
    }
  }
  return film;
}

// Runs `cnn` on (B*V, 3, S, S) maps; with FiLM each conv's channels are scaled and
// shifted from the instruction, one (gamma, beta) per sample shared by its views.
torch::Tensor RunCnn(torch::nn::Sequential& cnn, torch::nn::ModuleList* film, torch::Tensor maps,
                     const torch::Tensor& language, int64_t batch, int64_t views) {
  if (film == nullptr) return cnn->forward(maps);
  size_t conv = 0;
  for (size_t i = 0; i < cnn->size(); ++i) {
    if (auto* convolution = cnn->ptr(i)->as<torch::nn::Conv2d>()) {
      maps = Modulate(convolution->forward(maps), (*film)[conv++]->as<torch::nn::Linear>()->forward(language), batch,
                      views);
    } else {
      maps = torch::relu(maps);
    }
  }
  return maps;
}

}  // namespace

S2TransformerImpl::S2TransformerImpl(const S2Config& config) : config_(config) {
  const ModelInputs& in = config.inputs;
  if (config.encoder == "keypoint-cnn") {
    InitKeypointCnnEncoder();
  } else if (config.encoder != "patches") {
    throw std::invalid_argument("S2: unknown encoder '" + config.encoder + "' (expected patches or keypoint-cnn)");
  } else {
    InitPatchEncoder();
  }
  word_ = register_module("word", torch::nn::Embedding(in.vocabulary_size, config.width));
  proprio_ = register_module("proprio", torch::nn::Linear(in.proprio_dim, config.width));
  head_ = register_module("head", torch::nn::Linear(config.width, in.action_dim));
  norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({config.width})));
  if (config.aux_dim > 0) aux_head_ = register_module("aux_head", torch::nn::Linear(config.width, config.aux_dim));
  word_position_ = register_parameter("word_position", torch::randn({in.max_tokens, config.width}) * 0.02);
  queries_ = register_parameter("queries", torch::randn({config.chunk, config.width}) * 0.02);
  type_ = register_parameter("type", torch::randn({4, config.width}) * 0.02);  // image, word, proprio, query
  auto layer = torch::nn::TransformerEncoderLayer(torch::nn::TransformerEncoderLayerOptions(config.width, config.heads)
                                                      .dim_feedforward(config.feedforward)
                                                      .dropout(config.dropout));
  encoder_ = register_module("encoder", torch::nn::TransformerEncoder(layer, config.layers));
}

void S2TransformerImpl::InitKeypointCnnEncoder() {
  const S2Config& config = config_;
  const int views = config.inputs.num_views, k = config.keypoints;
  if (k <= 0) throw std::invalid_argument("S2: encoder keypoint-cnn needs keypoints > 0");
  if (config.cnn_channels <= 0) throw std::invalid_argument("S2: cnn_channels must be > 0");
  cnn_ = register_module("cnn", KeypointCnn(config.cnn_channels, k));
  if (config.film) film_ = register_module("film", FilmFor(cnn_, config.width));
  point_projection_ = register_parameter("point_projection", torch::randn({views * k, 2, config.width}) * 0.4);
  point_identity_ = register_parameter("point_identity", torch::randn({views * k, config.width}) * 0.02);
  keypoint_token_ = register_module("keypoint_token", torch::nn::Linear(2 * k, config.width));
  keypoint_position_ = register_parameter("keypoint_position", torch::randn({views, config.width}) * 0.02);
}

void S2TransformerImpl::InitPatchEncoder() {
  const S2Config& config = config_;
  const ModelInputs& in = config.inputs;
  if (in.image_size % config.patch != 0) throw std::invalid_argument("S2: image_size must be a multiple of patch");
  const int patches = (in.image_size / config.patch) * (in.image_size / config.patch);
  // A convolutional stem instead of one linear patch projection: it trains faster and
  // localises small objects better from a few thousand demonstrations.
  if (config.patch < 2 || (config.patch & (config.patch - 1)) != 0) {
    throw std::invalid_argument("S2: patch must be a power of two >= 2");
  }
  torch::nn::Sequential stem;
  torch::nn::ModuleList film;
  int channels = 3;
  for (int stride = 2; stride <= config.patch; stride *= 2) {
    const int out = stride == config.patch ? config.width : std::max(16, config.width * stride / config.patch / 2 * 2);
    stem->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(channels, out, 3).stride(2).padding(1)));
    if (stride != config.patch) stem->push_back(torch::nn::ReLU());
    if (config.film) {
      // FiLM starts as the identity (zero weights): the language only adds what it learns.
      torch::nn::Linear modulation(config.width, 2 * out);
      torch::nn::init::zeros_(modulation->weight);
      torch::nn::init::zeros_(modulation->bias);
      film->push_back(modulation);
    }
    channels = out;
  }
  patchify_ = register_module("patchify", stem);
  if (config.film) film_ = register_module("film", film);
  if (config.keypoints > 0) {
    if (config.patch < 4) throw std::invalid_argument("S2: keypoints need a patch of at least 4 (a stride-4 stem map)");
    // The stride-4 map is the output of the stem's second conv (and its ReLU).
    const int stride4_channels = patchify_[2]->as<torch::nn::Conv2d>()->options.out_channels();
    keypoint_maps_ = register_module(
        "keypoint_maps", torch::nn::Conv2d(torch::nn::Conv2dOptions(stride4_channels, config.keypoints, 3).padding(1)));
    keypoint_token_ = register_module("keypoint_token", torch::nn::Linear(2 * config.keypoints, config.width));
    // Starts as a constant token per view, so a fine-tune that adds the branch starts
    // close to its initial model.
    torch::nn::init::zeros_(keypoint_token_->weight);
    keypoint_position_ = register_parameter("keypoint_position", torch::randn({in.num_views, config.width}) * 0.02);
  }
  image_position_ = register_parameter("image_position", torch::randn({in.num_views * patches, config.width}) * 0.02);
}

torch::Tensor SquashActions(const torch::Tensor& raw) {
  const int64_t dim = raw.size(-1);
  if (dim > 7 && dim % 7 == 0) {  // several arms: each arm's 7 entries end with its gripper
    std::vector<int64_t> per_arm(raw.sizes().begin(), raw.sizes().end());
    per_arm.back() = dim / 7;
    per_arm.push_back(7);
    return SquashActions(raw.reshape(per_arm)).reshape(raw.sizes());
  }
  return torch::cat({torch::tanh(raw.slice(-1, 0, dim - 1)), torch::tanh(0.5 * raw.slice(-1, dim - 1, dim))}, -1);
}

torch::Tensor S2TransformerImpl::forward(const torch::Tensor& images, const torch::Tensor& proprio,
                                         const torch::Tensor& tokens) {
  return SquashActions(raw(images, proprio, tokens));
}

torch::Tensor S1CnnImpl::forward(const torch::Tensor& images, const torch::Tensor& proprio,
                                 const torch::Tensor& tokens) {
  return SquashActions(raw(images, proprio, tokens));
}

// (B, V, 3, S, S) -> (B, V * patches, W). With FiLM every conv's output is scaled and
// shifted per channel from the instruction, so the stem looks for what the task names.
// With keypoints, the stride-4 map (after the second conv's ReLU) also gives K spatial-
// softmax keypoints per view, one token each view.
torch::Tensor S2TransformerImpl::Patchify(const torch::Tensor& images, const torch::Tensor& tokens,
                                          torch::Tensor* keypoint_tokens) {
  const int64_t batch = images.size(0), views = images.size(1), size = images.size(3);
  torch::Tensor x = images.reshape({batch * views, 3, size, size}) - 0.5;
  const torch::Tensor language = config_.film ? PooledWords(word_, tokens) : torch::Tensor();
  torch::Tensor stride4;
  size_t conv = 0;
  for (size_t i = 0; i < patchify_->size(); ++i) {
    const std::shared_ptr<torch::nn::Module> layer = patchify_->ptr(i);
    if (auto* convolution = layer->as<torch::nn::Conv2d>()) {
      x = convolution->forward(x);
      // One (gamma, beta) per sample, shared by its views: (B, 2C) -> (B*V, C, 1, 1) each.
      if (config_.film) x = Modulate(x, film_[conv]->as<torch::nn::Linear>()->forward(language), batch, views);
      ++conv;
    } else {
      x = torch::relu(x);
      if (conv == 2) stride4 = x;
    }
  }
  if (!stride4.defined()) stride4 = torch::relu(x);  // patch 4: the stem's last conv is the stride-4 one
  if (keypoint_tokens != nullptr && config_.keypoints > 0) {
    const torch::Tensor points = SpatialSoftmax(keypoint_maps_->forward(stride4)).reshape({batch, views, -1});
    *keypoint_tokens = keypoint_token_->forward(points) + keypoint_position_;
  }
  return x.flatten(2).transpose(1, 2).reshape({batch, -1, config_.width});
}

// Each keypoint's (x, y) through its own projection plus its identity, then per view a
// summary token of all its keypoints (what System 1's MLP sees at once).
torch::Tensor S2TransformerImpl::KeypointCnnTokens(const torch::Tensor& images, const torch::Tensor& tokens) {
  const int64_t batch = images.size(0), views = images.size(1), size = images.size(3), k = config_.keypoints;
  const torch::Tensor language = config_.film ? PooledWords(word_, tokens) : torch::Tensor();
  const torch::Tensor maps = RunCnn(cnn_, config_.film ? &film_ : nullptr,
                                    images.reshape({batch * views, 3, size, size}) - 0.5, language, batch, views);
  const torch::Tensor points = SpatialSoftmax(maps);  // (B*V, 2K): K x's, then K y's
  const torch::Tensor coords =
      points.reshape({batch, views, 2, k}).permute({0, 1, 3, 2}).reshape({batch, views * k, 2});
  const torch::Tensor per_point = (coords.unsqueeze(-1) * point_projection_).sum(2) + point_identity_;
  const torch::Tensor per_view = keypoint_token_->forward(points.reshape({batch, views, 2 * k})) + keypoint_position_;
  return torch::cat({per_point, per_view}, 1);
}

torch::Tensor S2TransformerImpl::raw(const torch::Tensor& images, const torch::Tensor& proprio,
                                     const torch::Tensor& tokens) {
  return RawWithAux(images, proprio, tokens, nullptr);
}

torch::Tensor S2TransformerImpl::RawWithAux(const torch::Tensor& images, const torch::Tensor& proprio,
                                            const torch::Tensor& tokens, torch::Tensor* aux) {
  const int64_t batch = images.size(0);
  torch::Tensor patches;
  if (config_.encoder == "keypoint-cnn") {
    patches = KeypointCnnTokens(images, tokens) + type_[0];
  } else {
    torch::Tensor keypoints;
    patches = Patchify(images, tokens, &keypoints) + image_position_ + type_[0];
    if (keypoints.defined()) patches = torch::cat({patches, keypoints + type_[0]}, 1);  // image tokens too
  }
  const torch::Tensor words = word_->forward(tokens) + word_position_.slice(0, 0, tokens.size(1)) + type_[1];
  const torch::Tensor body = proprio_->forward(proprio).unsqueeze(1) + type_[2];
  const torch::Tensor queries = (queries_ + type_[3]).unsqueeze(0).expand({batch, -1, -1});
  // Padding words are masked out of attention.
  const torch::Tensor pad = torch::cat({torch::zeros({batch, patches.size(1)}, torch::kBool), tokens == 0,
                                        torch::zeros({batch, 1 + config_.chunk}, torch::kBool)},
                                       1);
  torch::Tensor sequence = torch::cat({patches, words, body, queries}, 1).transpose(0, 1);  // (T, B, W)
  sequence = encoder_->forward(sequence, {}, pad);
  const torch::Tensor out = sequence.slice(0, sequence.size(0) - config_.chunk).transpose(0, 1);
  if (aux != nullptr) {
    if (config_.aux_dim <= 0) throw std::logic_error("S2: RawWithAux on a model without an auxiliary head");
    // The proprio token has attended to every view and word: it is asked where the goal is.
    *aux = aux_head_->forward(sequence[sequence.size(0) - config_.chunk - 1]);
  }
  return head_->forward(norm_->forward(out));
}

S1CnnImpl::S1CnnImpl(const S1Config& config) : config_(config) {
  const ModelInputs& in = config.inputs;
  namespace nn = torch::nn;
  encoder_ = register_module("encoder", KeypointCnn(config.channels, config.keypoints));
  word_ = register_module("word", nn::Embedding(in.vocabulary_size, 32));
  if (config.film) film_ = register_module("film", FilmFor(encoder_, 32));
  const int features = in.num_views * 2 * config.keypoints + 32 + in.proprio_dim;
  head_ = register_module(
      "head", nn::Sequential(nn::Linear(features, config.hidden), nn::ReLU(), nn::Linear(config.hidden, config.hidden),
                             nn::ReLU(), nn::Linear(config.hidden, config.chunk * in.action_dim)));
  if (config.aux_dim > 0) aux_head_ = register_module("aux_head", nn::Linear(features, config.aux_dim));
}

torch::Tensor S1CnnImpl::raw(const torch::Tensor& images, const torch::Tensor& proprio, const torch::Tensor& tokens) {
  return RawWithAux(images, proprio, tokens, nullptr);
}

torch::Tensor S1CnnImpl::RawWithAux(const torch::Tensor& images, const torch::Tensor& proprio,
                                    const torch::Tensor& tokens, torch::Tensor* aux) {
  const int64_t batch = images.size(0), views = images.size(1), size = images.size(3);
  const torch::Tensor language = PooledWords(word_, tokens);
  // With FiLM the keypoints look for what the instruction names.
  const torch::Tensor maps = RunCnn(encoder_, config_.film ? &film_ : nullptr,
                                    images.reshape({batch * views, 3, size, size}) - 0.5, language, batch, views);
  const torch::Tensor features = SpatialSoftmax(maps).reshape({batch, -1});
  const torch::Tensor x = torch::cat({features, language, proprio}, 1);
  if (aux != nullptr) {
    if (config_.aux_dim <= 0) throw std::logic_error("S1: RawWithAux on a model without an auxiliary head");
    *aux = aux_head_->forward(x);
  }
  return head_->forward(x).reshape({batch, config_.chunk, config_.inputs.action_dim});
}

// Manifests from before FiLM, the auxiliary head, keypoint tokens or the keypoint-CNN
// encoder lack those keys: they read as the defaults (off, 0, "patches", 32).
nlohmann::json ToJson(const S2Config& c) { return ConfigToJson(c); }
nlohmann::json ToJson(const S1Config& c) { return ConfigToJson(c); }
S2Config S2ConfigFromJson(const nlohmann::json& j) { return ConfigFromJson<S2Config>(j, "s2 model_config"); }
S1Config S1ConfigFromJson(const nlohmann::json& j) { return ConfigFromJson<S1Config>(j, "s1 model_config"); }

namespace {

template <typename Holder>
class HeldModel : public ChunkModel {
 public:
  HeldModel(Holder model, int chunk) : model_(std::move(model)), chunk_(chunk) {}
  torch::Tensor Forward(const torch::Tensor& images, const torch::Tensor& proprio,
                        const torch::Tensor& tokens) override {
    return model_->forward(images, proprio, tokens);
  }
  torch::Tensor Raw(const torch::Tensor& images, const torch::Tensor& proprio, const torch::Tensor& tokens) override {
    return model_->raw(images, proprio, tokens);
  }
  torch::Tensor RawWithAux(const torch::Tensor& images, const torch::Tensor& proprio, const torch::Tensor& tokens,
                           torch::Tensor* aux) override {
    return model_->RawWithAux(images, proprio, tokens, aux);
  }
  torch::nn::Module& module() override { return *model_; }
  int chunk() const override { return chunk_; }

 private:
  Holder model_;
  int chunk_;
};

}  // namespace

std::unique_ptr<ChunkModel> MakeChunkModel(const std::string& system, const nlohmann::json& config) {
  if (system == "s2") {
    const S2Config c = S2ConfigFromJson(config);
    return std::make_unique<HeldModel<S2Transformer>>(S2Transformer(c), c.chunk);
  }
  if (system == "s1") {
    const S1Config c = S1ConfigFromJson(config);
    return std::make_unique<HeldModel<S1Cnn>>(S1Cnn(c), c.chunk);
  }
  throw std::invalid_argument("unknown model system '" + system + "' (expected s1 or s2)");
}

void KeepTensorMemoryInHeap() {
  static const bool done = [] {
    mallopt(M_MMAP_MAX, 0);              // large blocks come from the heap too
    mallopt(M_TRIM_THRESHOLD, INT_MAX);  // and freed ones stay there for the next step
    mallopt(M_TOP_PAD, 256 << 20);       // the heap grows in 256 MB steps (address space; touched pages only)
    return true;
  }();
  (void)done;
}

std::vector<std::string> SuiteVocabulary(const std::vector<std::string>& task_names) {
  std::set<std::string> suites;
  for (const sim::TaskSpec& task : sim::AllTasks()) {
    if (std::find(task_names.begin(), task_names.end(), task.name) != task_names.end()) suites.insert(task.suite);
  }
  if (suites.empty()) suites.insert("spatial");
  std::set<std::string> words;
  for (const sim::TaskSpec& task : sim::AllTasks()) {
    if (suites.count(task.suite) == 0) continue;
    std::istringstream stream(task.instruction);
    std::string word;
    while (stream >> word) {
      std::transform(word.begin(), word.end(), word.begin(), ::tolower);
      words.insert(word);
    }
  }
  return std::vector<std::string>(words.begin(), words.end());
}

std::vector<int64_t> Tokenize(const std::string& instruction, const std::vector<std::string>& vocabulary,
                              int max_tokens) {
  std::vector<int64_t> tokens(max_tokens, 0);
  std::istringstream stream(instruction);
  std::string word;
  int n = 0;
  while (stream >> word && n < max_tokens) {
    std::transform(word.begin(), word.end(), word.begin(), ::tolower);
    const auto found = std::find(vocabulary.begin(), vocabulary.end(), word);
    tokens[n++] = found == vocabulary.end() ? 1 : 2 + (found - vocabulary.begin());
  }
  return tokens;
}

}  // namespace ems::learning
