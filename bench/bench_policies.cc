// Benchmark: inference latency of the learned policies (p50/p99 at 1 and 2 torch
// threads) and training throughput (samples/s), measured side by side. Not a test.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <torch/torch.h>

#include "learning/policy.h"
#include "learning/torch/models.h"
#include "procs/flags.h"

namespace {

using namespace ems;

constexpr const char* kUsage = R"(usage: ems bench policies [--s2 DIR] [--s1 DIR] [--calls N]

Loads the two model folders (default models/s2 and models/s1), runs N inferences each
(default 200) on 128x128 views at 1 and at 2 torch threads, interleaved, and prints
p50/p99 latency; then times training steps (batch 64) of each architecture.
)";

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace

int main(int argc, char** argv) {
  try {
    procs::Flags flags(argc, argv, kUsage, {"s2", "s1", "calls"}, {});
    const char* root = std::getenv("EMS_ROOT");
    const std::string base = root ? root : ".";
    const std::vector<std::pair<std::string, std::string>> models = {
        {"S2 (transformer, chunk 5+1)", flags.Get("s2", base + "/models/s2")},
        {"S1 (CNN, single step)", flags.Get("s1", base + "/models/s1")}};
    const int calls = flags.GetInt("calls", 200);
    learning::Observation observation;
    std::vector<uint8_t> pixels(128 * 128 * 3);
    for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(i * 7);
    observation.images = {{"agentview", 128, 128, pixels}, {"eye_in_hand", 128, 128, pixels}};
    std::printf("| model | threads | p50 ms | p99 ms |\n|---|---|---|---|\n");
    for (const auto& [name, dir] : models) {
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
        std::printf("| %s | %d | %.2f | %.2f |\n", name.c_str(), threads, Percentile(ms[threads - 1], 0.5),
                    Percentile(ms[threads - 1], 0.99));
      }
    }
    // Training throughput of each architecture at its default size, 2 threads.
    torch::set_num_threads(2);
    std::printf("\n| model | training samples/s (batch 64, 48x48, 2 threads) |\n|---|---|\n");
    for (const std::string system : {"s2", "s1"}) {
      learning::ModelInputs inputs;
      inputs.image_size = 48;
      nlohmann::json config;
      if (system == "s2") {
        learning::S2Config c;
        c.inputs = inputs;
        config = learning::ToJson(c);
      } else {
        learning::S1Config c;
        c.inputs = inputs;
        config = learning::ToJson(c);
      }
      auto model = learning::MakeChunkModel(system, config);
      torch::optim::AdamW optimizer(model->module().parameters(), torch::optim::AdamWOptions(1e-4));
      const torch::Tensor images = torch::rand({64, 2, 3, 48, 48});
      const torch::Tensor proprio = torch::randn({64, 11});
      const torch::Tensor tokens = torch::ones({64, 16}, torch::kLong);
      double seconds = 0;
      for (int step = 0; step < 8; ++step) {
        const auto start = std::chrono::steady_clock::now();
        const torch::Tensor loss = model->Forward(images, proprio, tokens).abs().mean();
        optimizer.zero_grad();
        loss.backward();
        optimizer.step();
        if (step >= 2) seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
      std::printf("| %s | %.0f |\n", system.c_str(), 6 * 64 / seconds);
    }
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ems bench policies: %s\n", error.what());
    return 2;
  }
}
