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
#include "sim/renderer.h"
#include "sim/world.h"

namespace ems::procs {
namespace {

constexpr const char* kUsage =
    R"(usage: ems_renderer --lcm-url URL [--lcm-buses CH=PORT,...] [--size PX] [--cameras a,b] [--jpeg-quality Q]
                    [--parallel-views] [--llvmpipe-threads N]

Renders every camera of the current task at each SIM_STATE and publishes CAMERAS
(one image_t per view, rows top-down). --jpeg-quality 0 (default) sends raw RGB;
1..100 sends JPEG (pixel format MJPEG). --parallel-views renders each view on its own
thread (the same pixels, sooner when a core is free). --llvmpipe-threads sets Mesa's
rasteriser threads (default 1; 0 draws in the calling thread, the launcher's default).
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
  }

  void OnState(const sim_state_t& m) {
    const auto found = episode_tasks_.find(m.episode_id);
    if (found == episode_tasks_.end()) {
      ++node_.status().stale_messages;  // no TASK for this episode yet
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
};

}  // namespace
}  // namespace ems::procs

int main(int argc, char** argv) {
  using namespace ems::procs;
  return ems::procs::RunMain("ems_renderer", [&] {
    Flags flags(argc, argv, kUsage,
                {"lcm-url", "lcm-buses", "size", "cameras", "jpeg-quality", "name", "llvmpipe-threads"},
                {"parallel-views"});
    ems::sim::RenderConfig config;
    config.width = config.height = flags.GetInt("size", 128);
    if (flags.Has("cameras")) config.cameras = SplitCommaList(flags.Get("cameras", ""));
    config.llvmpipe_threads = flags.GetInt("llvmpipe-threads", 1);
    const int quality = flags.GetInt("jpeg-quality", 0);
    if (quality < 0 || quality > 100) throw std::invalid_argument("--jpeg-quality must be 0..100");
    LcmNode node(flags.Get("name", "renderer"), flags.Get("lcm-url", ""), flags.Get("lcm-buses", ""));
    RendererProcess process(node, config, quality, flags.Has("parallel-views"));
    node.Run(nullptr, 0.05);
    return 0;
  });
}
