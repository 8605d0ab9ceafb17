#include "sim/renderer.h"

#include <GL/osmesa.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>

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
      std::memcpy(image.pixels.data() + row * row_bytes, bottom_up_.data() + (config_.height - 1 - row) * row_bytes,
                  row_bytes);
    }
    images.push_back(std::move(image));
  }
  return images;
}

// One further camera's renderer on its own thread. The thread builds the renderer (so
// its GL context is current there), then renders each posted state until shut down.
struct ParallelRenderer::Worker {
  std::mutex mutex;
  std::condition_variable wake;
  const mjtNum* qpos = nullptr;  // the posted state; null when idle
  bool done = false;             // the posted state's image is ready
  bool quit = false;
  RgbImage image;
  std::exception_ptr error;
  std::thread thread;

  Worker(const mjModel& model, RenderConfig config) {
    bool ready = false;
    thread = std::thread([this, &model, config, &ready] {
      std::unique_ptr<OffscreenRenderer> renderer;
      try {
        renderer = std::make_unique<OffscreenRenderer>(model, config);
      } catch (...) {
        error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mutex);
        ready = true;
      }
      wake.notify_all();
      if (!renderer) return;
      std::unique_lock<std::mutex> lock(mutex);
      while (true) {
        wake.wait(lock, [this] { return quit || qpos != nullptr; });
        if (quit) return;
        const mjtNum* state = qpos;
        lock.unlock();
        RgbImage rendered;
        std::exception_ptr failure;
        try {
          rendered = std::move(renderer->Render(state).front());
        } catch (...) {
          failure = std::current_exception();
        }
        lock.lock();
        image = std::move(rendered);
        error = failure;
        qpos = nullptr;
        done = true;
        wake.notify_all();
      }
    });
    std::unique_lock<std::mutex> lock(mutex);
    wake.wait(lock, [&ready] { return ready; });
    if (error) {
      lock.unlock();
      thread.join();
      std::rethrow_exception(error);
    }
  }
  ~Worker() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      quit = true;
    }
    wake.notify_all();
    if (thread.joinable()) thread.join();
  }
  void Post(const mjtNum* state) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      qpos = state;
      done = false;
    }
    wake.notify_all();
  }
  RgbImage Collect() {
    std::unique_lock<std::mutex> lock(mutex);
    wake.wait(lock, [this] { return done; });
    done = false;
    if (error) std::rethrow_exception(std::exchange(error, nullptr));
    return std::move(image);
  }
};

ParallelRenderer::ParallelRenderer(const mjModel& model, RenderConfig config, bool one_thread_per_view)
    : config_(std::move(config)), nq_(model.nq) {
  if (config_.cameras.empty()) throw std::invalid_argument("ParallelRenderer: no camera configured");
  if (!one_thread_per_view) {
    first_ = std::make_unique<OffscreenRenderer>(model, config_);
    return;
  }
  RenderConfig one = config_;
  for (size_t view = 1; view < config_.cameras.size(); ++view) {
    one.cameras = {config_.cameras[view]};
    workers_.push_back(std::make_unique<Worker>(model, one));
  }
  one.cameras = {config_.cameras.front()};
  first_ = std::make_unique<OffscreenRenderer>(model, one);
}

ParallelRenderer::~ParallelRenderer() = default;

std::vector<RgbImage> ParallelRenderer::Render(const std::vector<double>& qpos) {
  if (static_cast<int>(qpos.size()) != nq_) {
    throw std::invalid_argument("Render: qpos has " + std::to_string(qpos.size()) + " values, the model needs " +
                                std::to_string(nq_));
  }
  return Render(qpos.data());
}

std::vector<RgbImage> ParallelRenderer::Render(const mjtNum* qpos) {
  for (auto& worker : workers_) worker->Post(qpos);
  std::vector<RgbImage> images;
  std::exception_ptr failure;
  try {
    images = first_->Render(qpos);
  } catch (...) {
    failure = std::current_exception();
  }
  // Collect every worker before rethrowing: none may still read qpos.
  for (auto& worker : workers_) {
    try {
      images.push_back(worker->Collect());
    } catch (...) {
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);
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
