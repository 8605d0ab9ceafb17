// Benchmark: inference latency of the learned policies (p50/p99 at 1 and 2 torch
// threads) and training throughput (samples/s), measured side by side. Not a test.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <torch/torch.h>

#include "learning/model_manifest.h"
#include "learning/policy.h"
#include "learning/remote/websocket_policy.h"
#include "learning/torch/models.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/launcher/listening_child.h"

namespace {

using namespace ems;

constexpr const char* kUsage = R"(usage: ems bench policies [--s2 DIR] [--s1 DIR] [--calls N] [--remote]

Loads the two model folders (default models/s2 and models/s1), runs N inferences each
(default 200) on 128x128 views at 1 and at 2 torch threads, interleaved, and prints
p50/p99 latency; then times training steps (batch 64, 2 threads) of each model's own
architecture at its own image size, as its manifest describes it.
--remote: only the websocket overhead instead: starts `ems_serve S2_DIR --port 0` on
127.0.0.1 and runs N calls through kind websocket (128 px views as rendered, float64
state) interleaved with N in-process calls (1 thread each); prints p50/p99 of both and
of the overhead per call (the call's wall time minus the server's own infer_ms:
encoding, loopback TCP, decoding).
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
  const bool cnn_tokens = m.system == "s2" && c.value("encoder", "patches") == "keypoint-cnn";
  if (cnn_tokens) {
    text += ", keypoint-CNN tokens (" + std::to_string(c.value("cnn_channels", 32)) + " channels)";
  } else if (m.system == "s2") {
    text += ", patch " + std::to_string(c.value("patch", 8));
  } else {
    text += ", " + std::to_string(c.value("channels", 32)) + " channels";
  }
  if (c.value("film", false)) text += ", FiLM";
  if (c.value("keypoints", 0) > 0) text += ", " + std::to_string(c.value("keypoints", 0)) + " keypoints";
  if (m.system == "s2") {
    text += ", " + std::to_string(m.chunk) + " predicted / " + std::to_string(m.executable) + " executed";
  } else {
    text += m.chunk > 1 ? ", " + std::to_string(m.chunk) + " predicted, temporal ensemble" : ", single step";
  }
  if (c.value("aux_dim", 0) > 0) text += ", aux head";
  return text;
}

// In-process S2 against the same model served by ems serve through kind websocket.
int BenchRemote(const std::string& s2_dir, int calls, const learning::Observation& observation) {
  const std::string bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path();
  launcher::ListeningChild server({bin_dir + "/ems_serve", s2_dir, "--port", "0"}, 60.0);
  learning::PolicyConfig local_config;
  local_config.kind = "ems-model";
  local_config.executable_actions = 5;
  local_config.redundant_actions = 1;
  local_config.model_path = s2_dir;
  learning::PolicyConfig remote_config = local_config;
  remote_config.kind = "websocket";
  remote_config.websocket.url = "ws://127.0.0.1:" + std::to_string(server.port());
  remote_config.websocket.image_size = 0;
  remote_config.websocket.resize = "none";
  auto local = learning::MakePolicy(local_config);
  auto remote = learning::MakePolicy(remote_config);
  const auto& remote_stats = dynamic_cast<const learning::WebsocketPolicy&>(*remote).stats();
  const learning::EpisodeInfo episode{1, "spatial", "red_cube_on_plate", "put the red cube on the plate", 0, 220};
  local->StartEpisode(episode);
  remote->StartEpisode(episode);
  torch::set_num_threads(1);
  for (int k = 0; k < 10; ++k) {  // warm-up (and the connection)
    local->Infer(observation);
    remote->Infer(observation);
  }
  std::vector<double> local_ms, remote_ms, overhead_ms;
  for (int k = 0; k < calls; ++k) {
    auto start = std::chrono::steady_clock::now();
    local->Infer(observation);
    local_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    start = std::chrono::steady_clock::now();
    remote->Infer(observation);
    remote_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    overhead_ms.push_back(remote_ms.back() - remote_stats.last_server_infer_ms);
  }
  std::printf("| S2 %s, %d calls each | p50 ms | p99 ms |\n|---|---|---|\n", s2_dir.c_str(), calls);
  std::printf("| in-process (ems-model, 1 thread) | %.2f | %.2f |\n", Percentile(local_ms, 0.5),
              Percentile(local_ms, 0.99));
  std::printf("| websocket to ems serve on 127.0.0.1 (whole call) | %.2f | %.2f |\n", Percentile(remote_ms, 0.5),
              Percentile(remote_ms, 0.99));
  std::printf("| overhead per call (whole call - server infer_ms) | %.2f | %.2f |\n", Percentile(overhead_ms, 0.5),
              Percentile(overhead_ms, 0.99));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    procs::Flags flags(argc, argv, kUsage, {"s2", "s1", "calls"}, {"remote"});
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
    if (flags.Has("remote")) return BenchRemote(models.front().first, calls, observation);
    std::printf("| model | architecture | threads | p50 ms | p99 ms |\n|---|---|---|---|---|\n");
    for (const auto& [dir, manifest] : models) {
      learning::PolicyConfig config;
      config.kind = "ems-model";
      config.executable_actions = 0;  // the manifest's
      config.model_path = dir;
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
