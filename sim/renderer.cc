#include "sim/renderer.h"

#include <GL/osmesa.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ems::sim {

// The OSMesa context and the colour buffer it draws into (unused by MuJoCo, which
// renders into its own off-screen framebuffer, but OSMesaMakeCurrent needs one).
struct OffscreenRenderer::GlContext {
  OSMesaContext context = nullptr;
  std::vector<uint8_t> buffer;
  ~GlContext() {
    if (context != nullptr) OSMesaDestroyContext(context);
  }
};

OffscreenRenderer::OffscreenRenderer(const mjModel& model, RenderConfig config)
    : config_(std::move(config)), model_(mj_copyModel(nullptr, &model)), data_(mj_makeData(model_.get())) {
  InstallMujocoErrorHandlers();
  if (config_.width < 1 || config_.height < 1) throw std::invalid_argument("render size must be positive");
  for (const std::string& name : config_.cameras) camera_ids_.push_back(RequireId(*model_, mjOBJ_CAMERA, name));
  model_->vis.global.offwidth = config_.width;
  model_->vis.global.offheight = config_.height;
  // llvmpipe reads its thread count when the context is created.
  const std::string threads = std::to_string(config_.llvmpipe_threads);
  setenv("LP_NUM_THREADS", threads.c_str(), 1);

  gl_ = std::make_unique<GlContext>();
  gl_->context = OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 8, nullptr);
  if (gl_->context == nullptr) throw std::runtime_error("OSMesaCreateContextExt failed");
  gl_->buffer.assign(static_cast<size_t>(config_.width) * config_.height * 4, 0);
  if (!OSMesaMakeCurrent(gl_->context, gl_->buffer.data(), GL_UNSIGNED_BYTE, config_.width, config_.height)) {
    throw std::runtime_error("OSMesaMakeCurrent failed");
  }
  mjv_defaultScene(&scene_);
  mjv_defaultOption(&option_);
  mjr_defaultContext(&context_);
  mjv_makeScene(model_.get(), &scene_, 2000);
  // Policies see plain shaded images: no reflections, skybox or shadows to pay for.
  scene_.flags[mjRND_SHADOW] = 0;
  scene_.flags[mjRND_REFLECTION] = 0;
  scene_.flags[mjRND_SKYBOX] = 0;
  mjr_makeContext(model_.get(), &context_, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  if (context_.currentBuffer != mjFB_OFFSCREEN) {
    mjr_freeContext(&context_);
    mjv_freeScene(&scene_);
    throw std::runtime_error("MuJoCo could not select its off-screen framebuffer");
  }
  bottom_up_.resize(static_cast<size_t>(config_.width) * config_.height * 3);
}

OffscreenRenderer::~OffscreenRenderer() {
  mjr_freeContext(&context_);
  mjv_freeScene(&scene_);
}

std::vector<RgbImage> OffscreenRenderer::Render(const std::vector<double>& qpos) {
  if (static_cast<int>(qpos.size()) != model_->nq) {
    throw std::invalid_argument("Render: qpos has " + std::to_string(qpos.size()) + " values, the model needs " +
                                std::to_string(model_->nq));
  }
  return Render(qpos.data());
}

std::vector<RgbImage> OffscreenRenderer::Render(const mjtNum* qpos) {
  mjModel* m = model_.get();
  mjData* d = data_.get();
  // Several renderers may share a thread (one per task model): make ours current.
  if (OSMesaGetCurrentContext() != gl_->context &&
      !OSMesaMakeCurrent(gl_->context, gl_->buffer.data(), GL_UNSIGNED_BYTE, config_.width, config_.height)) {
    throw std::runtime_error("OSMesaMakeCurrent failed");
  }
  std::copy(qpos, qpos + m->nq, d->qpos);
  mj_kinematics(m, d);
  mj_camlight(m, d);
  const mjrRect viewport = {0, 0, config_.width, config_.height};
  std::vector<RgbImage> images;
  images.reserve(camera_ids_.size());
  for (size_t view = 0; view < camera_ids_.size(); ++view) {
    mjvCamera camera;
    mjv_defaultCamera(&camera);
    camera.type = mjCAMERA_FIXED;
    camera.fixedcamid = camera_ids_[view];
    // The geoms are the same for every view: build them once, then only move the camera.
    if (view == 0) {
      mjv_updateScene(m, d, &option_, nullptr, &camera, mjCAT_ALL, &scene_);
    } else {
      mjv_updateCamera(m, d, &camera, &scene_);
    }
    mjr_render(viewport, &scene_, &context_);
    mjr_readPixels(bottom_up_.data(), nullptr, viewport, &context_);
    RgbImage image{config_.width, config_.height, std::vector<uint8_t>(bottom_up_.size())};
    const size_t row_bytes = static_cast<size_t>(config_.width) * 3;
    for (int row = 0; row < config_.height; ++row) {
      std::memcpy(image.pixels.data() + row * row_bytes,
                  bottom_up_.data() + (config_.height - 1 - row) * row_bytes, row_bytes);
    }
    images.push_back(std::move(image));
  }
  return images;
}

RgbImage SideBySide(const std::vector<RgbImage>& views) {
  RgbImage out;
  for (const RgbImage& view : views) {
    out.width += view.width;
    out.height = std::max(out.height, view.height);
  }
  out.pixels.assign(static_cast<size_t>(out.width) * out.height * 3, 0);
  int x = 0;
  for (const RgbImage& view : views) {
    for (int row = 0; row < view.height; ++row) {
      std::memcpy(out.pixels.data() + 3 * (static_cast<size_t>(row) * out.width + x), view.At(row, 0),
                  static_cast<size_t>(view.width) * 3);
    }
    x += view.width;
  }
  return out;
}

void WritePng(const RgbImage& image, const std::string& path) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite(path, bgr)) throw std::runtime_error("cannot write PNG " + path);
}

}  // namespace ems::sim
