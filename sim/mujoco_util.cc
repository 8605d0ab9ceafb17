#include "sim/mujoco_util.h"

#include <cstdio>
#include <stdexcept>
#include <vector>

namespace ems::sim {

namespace {

void ThrowingError(const char* message) { throw std::runtime_error(std::string("MuJoCo error: ") + message); }

void PrintingWarning(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

}  // namespace

void InstallMujocoErrorHandlers() {
  mju_user_error = ThrowingError;
  mju_user_warning = PrintingWarning;
}

ModelPtr LoadModelFromString(const std::string& mjcf, const std::string& what) {
  InstallMujocoErrorHandlers();
  // mjVFS holds 2000 fixed-size names: far too large for the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const std::string file_name = "scene.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file_name.c_str(), static_cast<int>(mjcf.size())) != 0) {
    throw std::runtime_error("cannot create the in-memory MJCF file for " + what);
  }
  const int index = mj_findFileVFS(vfs.get(), file_name.c_str());
  std::copy(mjcf.begin(), mjcf.end(), static_cast<char*>(vfs->filedata[index]));
  std::vector<char> error(1024, '\0');
  mjModel* model = mj_loadXML(file_name.c_str(), vfs.get(), error.data(), static_cast<int>(error.size()));
  mj_deleteVFS(vfs.get());
  if (model == nullptr) {
    throw std::runtime_error("MJCF of " + what + " does not compile: " + std::string(error.data()));
  }
  return ModelPtr(model);
}

int RequireId(const mjModel& model, mjtObj type, const std::string& name) {
  const int id = mj_name2id(&model, type, name.c_str());
  if (id < 0)
    throw std::invalid_argument("the model has no " + std::string(mju_type2Str(type)) + " named '" + name + "'");
  return id;
}

}  // namespace ems::sim
