// Benchmark: inference latency of the learned policies (p50/p99 at 1 and 2 torch
// threads) and training throughput (samples/s), measured side by side. Not a test.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <torch/torch.h>

#include "learning/model_manifest.h"
#include "learning/policy.h"
#include "learning/torch/models.h"
#include "procs/flags.h"

namespace {

using namespace ems;

constexpr const char* kUsage = R"(usage: ems bench policies [--s2 DIR] [--s1 DIR] [--calls N]

Loads the two model folders (default models/s2 and models/s1), runs N inferences each
(default 200) on 128x128 views at 1 and at 2 torch threads, interleaved, and prints
p50/p99 latency; then times training steps (batch 64, 2 threads) of each model's own
architecture at its own image size, as its manifest describes it.
)";

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

// "S2 transformer, 96 px, patch 16, FiLM, 10 predicted / 5 executed" from the manifest.
std::string Describe(const learning::ModelManifest& m) {
  const nlohmann::json& c = m.model_config;
  std::string text = m.system == "s2" ? "S2 transformer" : "S1 CNN";
  text += ", " + std::to_string(m.image_size) + " px";
  if (m.system == "s2") text += ", patch " + std::to_string(c.value("patch", 8));
  if (c.value("film", false)) text += ", FiLM";
  if (m.system == "s2") {
    text += ", " + std::to_string(m.chunk) + " predicted / " + std::to_string(m.executable) + " executed";
  } else {
    text += m.chunk > 1 ? ", " + std::to_string(m.chunk) + " predicted, temporal ensemble" : ", single step";
  }
  if (c.value("aux_dim", 0) > 0) text += ", aux head";
  return text;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    procs::Flags flags(argc, argv, kUsage, {"s2", "s1", "calls"}, {});
    const char* root = std::getenv("EMS_ROOT");
    const std::string base = root ? root : ".";
    std::vector<std::pair<std::string, learning::ModelManifest>> models;
    for (const char* system : {"s2", "s1"}) {
      const std::string dir = flags.Get(system, base + "/models/" + system);
      models.emplace_back(dir, learning::ReadManifest(dir));
    }
    const int calls = flags.GetInt("calls", 200);
    learning::Observation observation;
    std::vector<uint8_t> pixels(128 * 128 * 3);
    for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(i * 7);
    observation.images = {{"agentview", 128, 128, pixels}, {"eye_in_hand", 128, 128, pixels}};
    std::printf("| model | architecture | threads | p50 ms | p99 ms |\n|---|---|---|---|---|\n");
    for (const auto& [dir, manifest] : models) {
      learning::PolicyConfig config{"ems-model", 0, 0, 0, dir};
      auto policy = learning::MakePolicy(config);
      policy->StartEpisode({1, "spatial", "red_cube_on_plate", "put the red cube on the plate", 0, 220});
      std::vector<double> ms[2];
      for (int k = 0; k < 10; ++k) policy->Infer(observation);  // warm-up
      for (int k = 0; k < calls; ++k) {
        for (int threads = 1; threads <= 2; ++threads) {
          torch::set_num_threads(threads);
          const auto start = std::chrono::steady_clock::now();
          policy->Infer(observation);
          ms[threads - 1].push_back(
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
        }
      }
      for (int threads = 1; threads <= 2; ++threads) {
        std::printf("| %s | %s | %d | %.2f | %.2f |\n", dir.c_str(), Describe(manifest).c_str(), threads,
                    Percentile(ms[threads - 1], 0.5), Percentile(ms[threads - 1], 0.99));
      }
    }
    // Training throughput of each model's architecture at its own size, 2 threads (the
    // trainer's step: forward, L1, backward, AdamW; no data loading).
    torch::set_num_threads(2);
    std::printf("\n| model | architecture | training samples/s (batch 64, 2 threads) |\n|---|---|---|\n");
    for (const auto& [dir, manifest] : models) {
      auto model = learning::MakeChunkModel(manifest.system, manifest.model_config);
      torch::optim::AdamW optimizer(model->module().parameters(), torch::optim::AdamWOptions(1e-4));
      const int64_t s = manifest.image_size;
      const torch::Tensor images = torch::rand({64, 2, 3, s, s});
      const torch::Tensor proprio = torch::randn({64, static_cast<int64_t>(manifest.proprio_mean.size())});
      const torch::Tensor tokens = torch::ones({64, manifest.max_tokens}, torch::kLong);
      double seconds = 0;
      for (int step = 0; step < 8; ++step) {
        const auto start = std::chrono::steady_clock::now();
        const torch::Tensor loss = model->Forward(images, proprio, tokens).abs().mean();
        optimizer.zero_grad();
        loss.backward();
        optimizer.step();
        if (step >= 2) seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
      std::printf("| %s | %s | %.0f |\n", dir.c_str(), Describe(manifest).c_str(), 6 * 64 / seconds);
    }
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ems bench policies: %s\n", error.what());
    return 2;
  }
}
