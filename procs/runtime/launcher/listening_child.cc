#include "procs/runtime/launcher/listening_child.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <thread>

namespace ems::launcher {

ListeningChild::ListeningChild(const std::vector<std::string>& argv, double timeout_s) {
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) throw std::runtime_error("cannot create a pipe for " + argv.at(0));
  pid_ = fork();
  if (pid_ < 0) throw std::runtime_error("cannot fork for " + argv.at(0));
  if (pid_ == 0) {
    dup2(pipe_fds[1], STDOUT_FILENO);
    std::vector<char*> args;
    for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  close(pipe_fds[1]);
  const std::string marker = "listening on 127.0.0.1:";
  std::string output;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (port_ == 0) {
    const int left_ms = static_cast<int>(
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count());
    pollfd poll_fd{pipe_fds[0], POLLIN, 0};
    char chunk[256];
    const ssize_t got = left_ms > 0 && poll(&poll_fd, 1, left_ms) > 0 ? read(pipe_fds[0], chunk, sizeof(chunk)) : -1;
    if (got <= 0) {
      close(pipe_fds[0]);
      Stop();
      throw std::runtime_error(argv.at(0) + " did not report a port (output: '" + output + "')");
    }
    output.append(chunk, static_cast<size_t>(got));
    const size_t at = output.find(marker);
    const size_t end = at == std::string::npos ? at : output.find('\n', at);
    if (end != std::string::npos) port_ = std::stoi(output.substr(at + marker.size(), end - at - marker.size()));
  }
  close(pipe_fds[0]);
}

int ListeningChild::Stop() {
  if (pid_ <= 0) return -1;
  kill(pid_, SIGTERM);
  int status = -1;
  for (int waited_ms = 0; waited_ms < 2000; waited_ms += 10) {
    const pid_t done = waitpid(pid_, &status, WNOHANG);
    if (done == pid_) break;
    if (waited_ms + 10 >= 2000) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

ListeningChild::~ListeningChild() { Stop(); }

}  // namespace ems::launcher
