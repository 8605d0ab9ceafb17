#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace ems::launcher {

// A server started as a child process that reports its port on stdout with a line
// containing "listening on 127.0.0.1:PORT" (ems serve, the Python test peer) — so a
// caller can pass port 0 and never race for a port. Stops the child (SIGTERM, then
// SIGKILL after 2 s) when destroyed. stderr is inherited; stdout is read only up to
// that line. Not copyable.
class ListeningChild {
 public:
  // Throws std::runtime_error with the child's output when it exits or stays silent
  // for timeout_s.
  ListeningChild(const std::vector<std::string>& argv, double timeout_s);
  ~ListeningChild();
  ListeningChild(const ListeningChild&) = delete;
  ListeningChild& operator=(const ListeningChild&) = delete;

  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  // Stops the child now; returns its exit status as WaitForExit.
  int Stop();

 private:
  pid_t pid_ = -1;
  int port_ = 0;
};

}  // namespace ems::launcher
