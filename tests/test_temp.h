#pragma once
// Temporary paths for tests. ctest runs the suite's tests as parallel processes, and two
// `./ems test` runs may share one machine: a fixed name in the temp folder is written by
// several of them at once. Every test process gets its own directory instead (mkdtemp,
// removed at exit), so no two processes ever share a temporary path.

#include <stdlib.h>

#include <filesystem>
#include <stdexcept>
#include <string>

namespace ems::testing {

namespace internal {

class ProcessTempDir {
 public:
  ProcessTempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "ems_test_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("cannot create a temporary directory from " + pattern);
    }
    path_ = pattern;
  }
  ~ProcessTempDir() {
    // EMS_KEEP_TEST_TMP=1 keeps the files of a failing test for a look.
    if (::getenv("EMS_KEEP_TEST_TMP") != nullptr) return;
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  ProcessTempDir(const ProcessTempDir&) = delete;
  ProcessTempDir& operator=(const ProcessTempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline const ProcessTempDir& ThisProcessTempDir() {
  static const ProcessTempDir dir;
  return dir;
}

}  // namespace internal

/// The directory private to this test process (created on first use, removed at exit).
inline std::string TempDir() { return internal::ThisProcessTempDir().path().string(); }

/// `name` inside this process's private temp directory; whatever was there is removed.
inline std::string TempPath(const std::string& name) {
  const std::filesystem::path path = internal::ThisProcessTempDir().path() / name;
  std::filesystem::remove_all(path);
  return path.string();
}

}  // namespace ems::testing
