// renderer: its own copy of each task's model; on every SIM_STATE sets qpos and
// renders every named camera off-screen (OSMesa), publishing CAMERAS.
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>

#include "ems/camera_frame_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/task_t.hpp"
#include "lcmtypes/image_codec.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/node/channels.h"
#include "procs/runtime/node/lcm_node.h"
#include "procs/runtime/node/process_config.h"
#include "sim/renderer.h"
#include "sim/world.h"

namespace ems::procs {
namespace {

constexpr const char* kUsage =
    R"(usage: ems_renderer --lcm-url URL [--lcm-buses CH=PORT,...] [--config FILE] [--print-config]

FILE: the renderer's section as the launcher resolves it (the run folder's
config/renderer.json; procs/runtime/node/process_config.h, RendererProcessConfig):
size, cameras, jpeg_quality, parallel_views, llvmpipe_threads.
--print-config prints the defaults of that section as JSON (a file to start from).

Renders every camera of the current task at each SIM_STATE and publishes CAMERAS
(one image_t per view, rows top-down). jpeg_quality 0 (default) sends raw RGB;
1..100 sends JPEG (pixel format MJPEG). parallel_views renders each view on its own
thread (the same pixels, sooner when a core is free). llvmpipe_threads sets Mesa's
rasteriser threads (0, the default, draws in the calling thread).
)";

class RendererProcess {
 public:
  RendererProcess(LcmNode& node, sim::RenderConfig config, int jpeg_quality, bool parallel_views)
      : node_(node), config_(std::move(config)), jpeg_quality_(jpeg_quality), parallel_views_(parallel_views) {
    node_.Subscribe<task_t>(channels::kTask, [this](const task_t& m) { OnTask(m); });
    node_.Subscribe<sim_state_t>(channels::kSimState, [this](const sim_state_t& m) { OnState(m); });
  }

 private:
  void OnTask(const task_t& m) {
    auto& renderer = renderers_[m.task_name];
    if (!renderer) {
      const sim::World world(sim::FindTask(m.task_name));
      renderer = std::make_unique<sim::ParallelRenderer>(world.model(), config_, parallel_views_);
      // llvmpipe compiles its shaders on the first frame (~0.1 s): pay it now.
      renderer->Render(world.data().qpos);
    }
    episode_tasks_[m.episode_id] = renderer.get();
    // The episode before stays known (its last frames may still be asked for); older go.
    episode_tasks_.erase(episode_tasks_.begin(), episode_tasks_.lower_bound(m.episode_id - 1));
    // SIM_STATE on a bus of its own can come before its episode's TASK: render those now,
    // in tick order.
    if (early_episode_ == m.episode_id) {
      const std::map<int, sim_state_t> early = std::move(early_states_);
      early_states_.clear();
      early_episode_ = -1;
      for (const auto& [tick, state] : early) OnState(state);
    }
  }

  void OnState(const sim_state_t& m) {
    const auto found = episode_tasks_.find(m.episode_id);
    if (found == episode_tasks_.end()) {
      // No TASK for this episode yet: the states of the newest such episode wait for it
      // (the sim runs up to camera_lag ticks ahead of the frames; a few are kept).
      const bool newer = episode_tasks_.empty() || m.episode_id > episode_tasks_.rbegin()->first;
      if (!newer || m.episode_id < early_episode_) {
        ++node_.status().stale_messages;
        return;
      }
      if (m.episode_id > early_episode_) {
        node_.status().stale_messages += static_cast<int64_t>(early_states_.size());
        early_states_.clear();
        early_episode_ = m.episode_id;
      }
      early_states_[m.tick] = m;  // a re-published tick: the newest copy
      constexpr size_t kMaxEarlyStates = 8;
      if (early_states_.size() > kMaxEarlyStates) {
        early_states_.erase(early_states_.begin());
        ++node_.status().stale_messages;
      }
      return;
    }
    sim::ParallelRenderer& renderer = *found->second;
    if (m.nq != renderer.nq() || static_cast<int>(m.qpos.size()) != m.nq) {
      ++node_.status().bad_messages;
      return;
    }
    node_.status().episode_id = m.episode_id;
    const auto start = std::chrono::steady_clock::now();
    std::vector<sim::RgbImage> views = renderer.Render(m.qpos);
    camera_frame_t frame{};
    frame.utime = m.utime;
    frame.episode_id = m.episode_id;
    frame.tick = m.tick;
    frame.num_views = static_cast<int32_t>(views.size());
    frame.view_names = config_.cameras;
    for (sim::RgbImage& view : views) {
      frame.images.push_back(
          lcmtypes::EncodeImage(view.width, view.height, std::move(view.pixels), jpeg_quality_, m.utime));
    }
    frame.render_ms = std::chrono::duration<float, std::milli>(std::chrono::steady_clock::now() - start).count();
    node_.Publish(channels::kCameras, frame);
  }

  LcmNode& node_;
  sim::RenderConfig config_;
  int jpeg_quality_;
  bool parallel_views_;
  std::map<std::string, std::unique_ptr<sim::ParallelRenderer>> renderers_;
  std::map<int64_t, sim::ParallelRenderer*> episode_tasks_;
  // The states of the newest episode whose TASK has not come yet, by tick.
  int64_t early_episode_ = -1;
  std::map<int, sim_state_t> early_states_;
};

}  // namespace
}  // namespace ems::procs

int main(int argc, char** argv) {
  using namespace ems::procs;
  return ems::procs::RunMain("ems_renderer", [&] {
    Flags flags(argc, argv, kUsage, {"lcm-url", "lcm-buses", "name", "config"}, {"print-config"});
    const auto settings_or_none = NodeSettings<RendererProcessConfig>(flags);
    if (!settings_or_none) return 0;
    const RendererProcessConfig& settings = *settings_or_none;
    ems::sim::RenderConfig config;
    config.width = config.height = settings.size;
    config.cameras = settings.cameras;
    config.llvmpipe_threads = settings.llvmpipe_threads;
    const int quality = settings.jpeg_quality;
    if (quality < 0 || quality > 100) throw std::invalid_argument("jpeg_quality must be 0..100");
    LcmNode node(flags.Get("name", "renderer"), flags.Get("lcm-url", ""), flags.Get("lcm-buses", ""));
    RendererProcess process(node, config, quality, settings.parallel_views);
    node.Run(nullptr, 0.05);
    return 0;
  });
}
