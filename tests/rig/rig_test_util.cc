#include "tests/rig/rig_test_util.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "logger/lcm_log_reader.h"
#include "procs/runtime/launcher/experiment.h"
#include "procs/runtime/launcher/supervisor.h"
#include "tests/test_temp.h"

namespace ems::rig_test {

bool InPrivateNetwork() {
  std::ifstream devices("/proc/net/dev");
  std::string line;
  int lines = 0;
  while (std::getline(devices, line)) {
    if (++lines <= 2) continue;  // headers
    const std::string name = line.substr(0, line.find(':'));
    if (name.find_first_not_of(' ') == std::string::npos) continue;
    if (name.substr(name.find_first_not_of(' ')) != "lo") return false;
  }
  return true;
}

namespace {

std::vector<std::string> LauncherArgv(const std::string& experiment, const std::vector<std::string>& args,
                                      const std::string& run_dir) {
  std::vector<std::string> argv = {std::string(EMS_BIN_DIR) + "/ems_launch",
                                   std::string(EMS_SOURCE_DIR) + "/experiments/" + experiment + ".yaml", "--out",
                                   run_dir, "--quiet"};
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

}  // namespace

pid_t LaunchInBackground(const std::string& experiment, const std::vector<std::string>& args,
                         const std::string& run_dir) {
  std::filesystem::create_directories(run_dir);
  setenv("EMS_ROOT", EMS_SOURCE_DIR, 1);
  std::filesystem::remove(run_dir + "/launch.out");
  return launcher::SpawnCommand(LauncherArgv(experiment, args, run_dir), run_dir + "/launch.out");
}

int WaitLauncher(pid_t pid, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(pid, SIGINT);
  std::this_thread::sleep_for(std::chrono::seconds(5));
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

LaunchResult Launch(const std::string& experiment, const std::vector<std::string>& args, const std::string& run_dir) {
  const pid_t pid = LaunchInBackground(experiment, args, run_dir);
  LaunchResult result;
  result.exit_code = WaitLauncher(pid, 300);
  result.output = ReadFile(run_dir + "/launch.out");
  return result;
}

std::vector<LoggedEvent> ReadLog(const std::string& path) {
  logger::LcmLogReader reader(path);
  std::vector<LoggedEvent> events;
  while (const lcm::LogEvent* event = reader.Next()) {
    const auto* data = static_cast<const uint8_t*>(event->data);
    events.push_back({event->channel, std::vector<uint8_t>(data, data + event->datalen), event->timestamp});
  }
  return events;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string FreshRunDir(const std::string& name) { return ems::testing::TempPath("rig_" + name); }

std::string LocalUrl(int port) { return launcher::LocalLcmUrl(port); }
int FreePort() { return launcher::PickFreeUdpPort(); }

std::string BinDir() { return EMS_BIN_DIR; }
std::string SourceDir() { return EMS_SOURCE_DIR; }

}  // namespace ems::rig_test
