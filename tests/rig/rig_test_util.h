#pragma once

#include <sys/types.h>

#include <map>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "lcmtypes/wire_check.h"

namespace ems::rig_test {

// Fails the calling test unless this process is in a network namespace whose only
// interface is loopback: the rig's multicast must never reach a real network.
// `./ems test` runs ctest in such a namespace.
bool InPrivateNetwork();

struct LaunchResult {
  int exit_code = -1;
  std::string output;  // stdout + stderr of the launcher
};

// Runs `ems_launch` on an experiment file of experiments/ with extra arguments, to
// completion. Output goes to `run_dir`.
LaunchResult Launch(const std::string& experiment, const std::vector<std::string>& args, const std::string& run_dir);
// The source tree (its experiments/ and models/).
std::string SourceDir();

// Starts `ems_launch` in the background; returns its pid. Output in run_dir/launch.out.
pid_t LaunchInBackground(const std::string& experiment, const std::vector<std::string>& args,
                         const std::string& run_dir);
// Waits for a background launcher; returns its exit code, or -1 after timeout_s (then kills it).
int WaitLauncher(pid_t pid, double timeout_s);

struct LoggedEvent {
  std::string channel;
  std::vector<uint8_t> data;
  int64_t timestamp_us = 0;  // the logger's receive time
};
std::vector<LoggedEvent> ReadLog(const std::string& path);

template <typename Message>
std::vector<Message> DecodeAll(const std::vector<LoggedEvent>& events, const std::string& channel) {
  std::vector<Message> out;
  for (const LoggedEvent& event : events) {
    if (event.channel != channel) continue;
    Message message;
    // The log holds whatever was published, forged lengths included: check them first.
    if (lcmtypes::WireLengthsFit(Message::getTypeName(), event.data.data(), event.data.size()) &&
        message.decode(event.data.data(), 0, static_cast<int>(event.data.size())) >= 0) {
      out.push_back(message);
    }
  }
  return out;
}

std::string ReadFile(const std::string& path);
// The build's bin/ folder (ems_launch, ems_analyze, ...).
std::string BinDir();
std::string FreshRunDir(const std::string& name);
std::string LocalUrl(int port);
int FreePort();

}  // namespace ems::rig_test
