#include "procs/node/lcm_node.h"

#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <stdexcept>

#include "procs/node/channels.h"

namespace ems::procs {

namespace {

// Signal handlers can only touch a lock-free flag; this one is the process's only
// global and is read by every LcmNode loop.
volatile std::sig_atomic_t stop_requested = 0;

void OnSignal(int) { stop_requested = 1; }

void InstallSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

}  // namespace

int64_t WallTimeUs() {
  return std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double MonotonicS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct LcmNode::Trampoline {
  LcmNode* node;
  std::function<void(const lcm::ReceiveBuffer*)> handler;
  void Handle(const lcm::ReceiveBuffer* buffer, const std::string& channel) {
    ++node->status_.messages_handled;
    try {
      handler(buffer);
    } catch (const std::exception& error) {
      ++node->status_.bad_messages;
      node->Log("error handling " + channel + ": " + error.what());
    }
  }
};

LcmNode::LcmNode(std::string name, const std::string& lcm_url) : name_(std::move(name)), lcm_(lcm_url) {
  if (!lcm_.good()) {
    throw std::runtime_error("cannot open LCM at '" + lcm_url +
                             "' (for udpm:// a multicast route is needed: ip route add 224.0.0.0/4 dev lo)");
  }
  InstallSignalHandlers();
  status_.name = name_;
  status_.pid = static_cast<int32_t>(getpid());
  status_.episode_id = -1;
}

LcmNode::~LcmNode() = default;

void LcmNode::AddRaw(const std::string& channel, std::function<void(const lcm::ReceiveBuffer*)> handler) {
  trampolines_.push_back(std::make_unique<Trampoline>(Trampoline{this, std::move(handler)}));
  lcm_.subscribe(channel, &Trampoline::Handle, trampolines_.back().get());
}

bool LcmNode::stopping() const { return stop_ || stop_requested != 0; }

void LcmNode::HandleFor(double timeout_s) {
  // handleTimeout, not select + handle: handle() blocks until a whole message is
  // assembled, which never happens when a fragment was lost.
  int handled = lcm_.handleTimeout(std::max(0, static_cast<int>(timeout_s * 1000.0)));
  while (handled > 0 && !stopping()) handled = lcm_.handleTimeout(0);
}

void LcmNode::Run(const std::function<void()>& periodic, double period_s) {
  while (!stopping()) {
    HandleFor(period_s);
    if (periodic) periodic();
    const double now = MonotonicS();
    if (now - last_status_s_ >= 0.5) PublishStatus();
  }
  PublishStatus();
}

void LcmNode::PublishStatus() {
  status_.utime = WallTimeUs();
  last_status_s_ = MonotonicS();
  lcm_.publish(channels::kProcessStatus, &status_);
}

void LcmNode::Log(const std::string& message) const {
  std::fprintf(stderr, "[%s] %s\n", name_.c_str(), message.c_str());
  std::fflush(stderr);
}

}  // namespace ems::procs
