#pragma once

#include <memory>
#include <string>

#include <mujoco/mujoco.h>

namespace ems::sim {

struct ModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
struct DataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Replaces MuJoCo's default error handler (which writes MUJOCO_LOG.TXT and waits for
// Enter on stdin, hanging any process under a launcher) with one that throws
// std::runtime_error, and its warning handler with one that prints to stderr.
// Idempotent; every entry point that touches MuJoCo calls it first.
void InstallMujocoErrorHandlers();

// Compiles an MJCF document held in memory. Throws std::runtime_error with MuJoCo's
// message (and `what` naming the document) when it does not compile.
ModelPtr LoadModelFromString(const std::string& mjcf, const std::string& what);

// mj_name2id that throws std::invalid_argument naming the missing object.
int RequireId(const mjModel& model, mjtObj type, const std::string& name);

}  // namespace ems::sim
