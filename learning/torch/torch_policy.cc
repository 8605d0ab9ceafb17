#include "learning/torch/torch_policy.h"

#include <torch/script.h>

#include <opencv2/imgproc.hpp>

#include "learning/observation_features.h"
#include "learning/temporal_ensemble.h"
#include "learning/torch/models.h"

namespace ems::learning {

namespace {

class TorchPolicy : public Policy {
 public:
  explicit TorchPolicy(const PolicyConfig& config) : config_(config), manifest_(ReadManifest(config.model_path)) {
    if (config_.kind != manifest_.kind) {
      throw std::invalid_argument("policy kind '" + config_.kind + "' but " + config.model_path +
                                  "/manifest.json says '" + manifest_.kind + "'");
    }
    torch::set_num_threads(1);
    KeepTensorMemoryInHeap();
    const std::string weights = config.model_path + "/" + manifest_.weights;
    try {
      if (manifest_.kind == "torchscript") {
        script_ = torch::jit::load(weights);
        script_.eval();
      } else {
        model_ = MakeChunkModel(manifest_.system, manifest_.model_config);
        torch::serialize::InputArchive archive;
        archive.load_from(weights);
        model_->module().load(archive);
        model_->module().eval();
      }
    } catch (const c10::Error& error) {
      throw std::invalid_argument(weights + " does not load as the manifest's " + manifest_.kind + " " +
                                  manifest_.system + ": " + error.what_without_backtrace());
    }
    if (model_ && model_->chunk() != manifest_.chunk) {
      throw std::invalid_argument(weights + ": chunk differs from the manifest");
    }
    executable_ =
        config_.executable_actions > 0 ? std::min(config_.executable_actions, manifest_.chunk) : manifest_.executable;
    // A slot's chunk carries the executed actions and the redundant ones its fuser blends
    // at a handoff, as a remote policy's does; the rest of a longer prediction stays here.
    // Without a slot's setting (ems serve) the whole predicted chunk goes out.
    sent_ = config_.executable_actions > 0
                ? std::min(manifest_.chunk, executable_ + std::max(0, config_.redundant_actions))
                : manifest_.chunk;
    ensemble_ = TemporalEnsemble(std::max(0.0, manifest_.temporal_ensemble_decay));
    arms_ = manifest_.action_dim / 7;
  }

  void StartEpisode(const EpisodeInfo& episode) override {
    tokens_ = Tokenize(episode.instruction, manifest_.vocabulary, manifest_.max_tokens);
    ensemble_.Reset();
  }

  ActionChunk Infer(const Observation& observation) override {
    torch::NoGradGuard no_grad;
    const int s = manifest_.image_size;
    const int views = static_cast<int>(manifest_.views.size());
    torch::Tensor images = torch::empty({1, views, 3, s, s});
    for (int v = 0; v < views; ++v) {
      const CameraImage* image = nullptr;
      for (const CameraImage& candidate : observation.images) {
        if (candidate.name == manifest_.views[v]) image = &candidate;
      }
      if (image == nullptr) throw std::invalid_argument("observation has no view '" + manifest_.views[v] + "'");
      const cv::Mat source(image->height, image->width, CV_8UC3, const_cast<uint8_t*>(image->rgb.data()));
      cv::Mat resized;
      cv::resize(source, resized, cv::Size(s, s), 0, 0, cv::INTER_AREA);
      images[0][v] =
          torch::from_blob(resized.data, {s, s, 3}, torch::kUInt8).permute({2, 0, 1}).to(torch::kFloat) / 255.0;
    }
    const int arms = 1 + static_cast<int>(observation.further_arms.size());
    if (arms != arms_) {
      throw std::invalid_argument(config_.model_path + " acts for " + std::to_string(arms_) +
                                  " arm(s), the observation has " + std::to_string(arms));
    }
    std::vector<float> features;
    for (int arm = 0; arm < arms; ++arm) {
      const robot::ArmState& r = Arm(observation, arm);
      const double pos[3] = {r.ee_position_m.x(), r.ee_position_m.y(), r.ee_position_m.z()};
      const double ori[3] = {r.ee_axis_angle_rad.x(), r.ee_axis_angle_rad.y(), r.ee_axis_angle_rad.z()};
      const double fingers[2] = {r.finger_left_m, r.finger_right_m};
      const std::array<float, kProprioDim> own = ProprioFeatures(pos, ori, fingers);
      features.insert(features.end(), own.begin(), own.end());
    }
    AppendQueuedActions(observation.queued_actions, &features);
    for (size_t i = 0; i < features.size() && i < manifest_.proprio_mean.size(); ++i) {
      features[i] = (features[i] - manifest_.proprio_mean[i]) / manifest_.proprio_std[i];
    }
    const torch::Tensor proprio =
        torch::from_blob(features.data(), {1, static_cast<int64_t>(features.size())}, torch::kFloat).clone();
    const torch::Tensor tokens =
        torch::from_blob(tokens_.data(), {1, static_cast<int64_t>(tokens_.size())}, torch::kLong).clone();
    torch::Tensor out;
    if (model_) {
      out = model_->Forward(images, proprio, tokens);
    } else {
      out = script_.forward({images, proprio, tokens}).toTensor();
    }
    const int width = 7 * arms_;
    if (out.dim() != 3 || out.size(0) != 1 || out.size(1) != manifest_.chunk || out.size(2) != width) {
      throw std::runtime_error("model output has shape " + std::to_string(out.dim()) + "-D, expected [1, " +
                               std::to_string(manifest_.chunk) + ", " + std::to_string(width) + "]");
    }
    out = out.contiguous().clamp(-1.0, 1.0);
    ActionChunk chunk;
    chunk.action_dim = width;
    chunk.num_executable = executable_;
    chunk.values.assign(out.data_ptr<float>(),
                        out.data_ptr<float>() + (ensembling() ? manifest_.chunk : sent_) * width);
    if (ensembling()) {
      // One action per tick: the step towards the mean of every stored prediction's target
      // for this tick.
      chunk.values = ensemble_.Add(observation.tick, chunk.values, MeasuredTcpPoses(observation));
      chunk.num_executable = 1;
    }
    return chunk;
  }

  bool needs_images() const override { return true; }
  bool needs_sim_state() const override { return false; }
  int queued_inputs() const override { return manifest_.queued_inputs; }
  std::string description() const override {
    // The network family, not the slot: a System 2 may be a larger keypoint CNN.
    const std::string& system = manifest_.system;
    const std::string network = system == "s1" ? "keypoint-cnn" : system == "s2" ? "transformer" : system;
    const std::string head = manifest_.kind + (network.empty() ? "" : " " + network) + " " + config_.model_path;
    if (ensembling()) return head + ", one action per tick, temporal ensemble of " + std::to_string(manifest_.chunk);
    return head + ", chunk " + std::to_string(executable_) + "+" + std::to_string(sent_ - executable_) +
           (manifest_.chunk > sent_ ? " of " + std::to_string(manifest_.chunk) + " predicted" : "") +
           (manifest_.action_lead > 0 ? ", from " + std::to_string(manifest_.action_lead) + " ticks ahead" : "") +
           (manifest_.queued_inputs > 0 ? ", reading the queue" : "");
  }

 private:
  PolicyConfig config_;
  ModelManifest manifest_;
  std::unique_ptr<ChunkModel> model_;
  torch::jit::script::Module script_;
  // The model's queued-action inputs: the queue's first queued_inputs actions; a queue
  // that holds fewer (the episode's first decision) is padded with holds (no motion,
  // the last queued gripper command, else open), which is what the arm does then.
  void AppendQueuedActions(const std::vector<float>& queued, std::vector<float>* features) const {
    const int k = manifest_.queued_inputs, width = 7 * arms_;
    if (k == 0) return;
    if (queued.size() % width != 0) {
      throw std::invalid_argument("queued actions of " + std::to_string(queued.size()) + " values for " +
                                  std::to_string(width) + " per action");
    }
    const size_t have = std::min(queued.size() / width, static_cast<size_t>(k));
    features->insert(features->end(), queued.begin(), queued.begin() + have * width);
    std::vector<float> hold(width, 0.0f);
    for (int g = 6; g < width; g += 7) hold[g] = queued.empty() ? -1.0f : queued[queued.size() - width + g];
    for (size_t j = have; j < static_cast<size_t>(k); ++j) features->insert(features->end(), hold.begin(), hold.end());
  }
  static const robot::ArmState& Arm(const Observation& observation, size_t arm) {
    return arm == 0 ? observation.robot : observation.further_arms[arm - 1];
  }
  static std::vector<Eigen::Isometry3d> MeasuredTcpPoses(const Observation& observation) {
    std::vector<Eigen::Isometry3d> poses;
    for (size_t arm = 0; arm <= observation.further_arms.size(); ++arm) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation() = Arm(observation, arm).ee_position_m;
      pose.linear() = Arm(observation, arm).ee_orientation.normalized().toRotationMatrix();
      poses.push_back(pose);
    }
    return poses;
  }
  bool ensembling() const { return manifest_.temporal_ensemble_decay >= 0 && executable_ == 1 && manifest_.chunk > 1; }

  std::vector<int64_t> tokens_;
  int arms_ = 1;  // the model's: 7 action entries and 11 proprio features each
  int executable_ = 1;
  int sent_ = 1;  // actions per published chunk (not ensembling)
  TemporalEnsemble ensemble_;
};

}  // namespace

std::unique_ptr<Policy> MakeTorchPolicy(const PolicyConfig& config) { return std::make_unique<TorchPolicy>(config); }

}  // namespace ems::learning
