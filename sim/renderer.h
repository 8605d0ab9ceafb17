#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "sim/mujoco_util.h"

namespace ems::sim {

struct RenderConfig {
  int width = 128;  // pixels per view
  int height = 128;
  std::vector<std::string> cameras = {"agentview", "eye_in_hand"};  // named MJCF cameras
  int llvmpipe_threads = 1;  // Mesa's software rasteriser threads (LP_NUM_THREADS)
};

// An RGB8 image, rows top-down, 3 bytes a pixel, no padding.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;
  const uint8_t* At(int row, int col) const { return pixels.data() + 3 * (row * width + col); }
};

// Off-screen MuJoCo rendering through OSMesa (no display, no GPU). Owns a copy of the
// model (its off-screen buffer is sized to the config before the GL context is made,
// which MuJoCo 2.2 cannot change afterwards), its own mjData, scene and GL context.
// One per thread: the GL context is made current on construction in this thread.
class OffscreenRenderer {
 public:
  // Throws std::invalid_argument for an unknown camera, std::runtime_error when no
  // OSMesa context or off-screen buffer can be created.
  OffscreenRenderer(const mjModel& model, RenderConfig config = {});
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // Renders every configured camera at the world state `qpos` (model.nq values).
  std::vector<RgbImage> Render(const std::vector<double>& qpos);
  std::vector<RgbImage> Render(const mjtNum* qpos);

  const RenderConfig& config() const { return config_; }
  const mjModel& model() const { return *model_; }

 private:
  struct GlContext;
  RenderConfig config_;
  ModelPtr model_;
  DataPtr data_;
  std::unique_ptr<GlContext> gl_;
  std::vector<int> camera_ids_;
  mjvScene scene_;
  mjvOption option_;
  mjrContext context_;
  std::vector<uint8_t> bottom_up_;
};

// Renders the views of one state in parallel: the calling thread renders the first
// camera, one worker thread per further camera the others, each with its own
// OffscreenRenderer (model copy, scene and GL context made current in its thread).
// The images are the same as OffscreenRenderer's with every camera, in the config's
// order (`ems bench render`: two 128-px views in ~0.8x the serial time on 2 cores).
// With one_thread_per_view false it is one OffscreenRenderer drawing every view.
class ParallelRenderer {
 public:
  // Throws as OffscreenRenderer does (a worker's failure is rethrown here).
  ParallelRenderer(const mjModel& model, RenderConfig config = {}, bool one_thread_per_view = true);
  ~ParallelRenderer();
  ParallelRenderer(const ParallelRenderer&) = delete;
  ParallelRenderer& operator=(const ParallelRenderer&) = delete;

  std::vector<RgbImage> Render(const std::vector<double>& qpos);
  std::vector<RgbImage> Render(const mjtNum* qpos);
  const RenderConfig& config() const { return config_; }
  int nq() const { return nq_; }

 private:
  struct Worker;
  RenderConfig config_;
  int nq_ = 0;
  std::unique_ptr<OffscreenRenderer> first_;
  std::vector<std::unique_ptr<Worker>> workers_;
};

// All views side by side in one image (for people to look at).
RgbImage SideBySide(const std::vector<RgbImage>& views);

// Writes an RGB image as PNG; throws std::runtime_error if it cannot.
void WritePng(const RgbImage& image, const std::string& path);

}  // namespace ems::sim
