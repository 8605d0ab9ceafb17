#include "procs/runtime/node/lcm_node.h"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <thread>

#include "lcmtypes/buses.h"
#include "procs/runtime/node/channels.h"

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

// The signals a standby waits for: SIGUSR1 (promoted), SIGINT and SIGTERM (stop).
sigset_t StandbySignals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGUSR1);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  return signals;
}

}  // namespace

void BlockStandbySignals() {
  const sigset_t signals = StandbySignals();
  sigprocmask(SIG_BLOCK, &signals, nullptr);
}

bool AwaitPromotionIfStandby() {
  const char* standby = std::getenv("EMS_STANDBY");
  if (standby == nullptr || std::string(standby) != "1") return true;
  // Blocked before the wait, so a promotion sent at any moment is kept pending, not lost.
  // The supervisor blocks them in the child before exec as well (the mask is inherited),
  // for a promotion that arrives while the process is still loading.
  const sigset_t signals = StandbySignals();
  sigprocmask(SIG_BLOCK, &signals, nullptr);
  int received = 0;
  while (sigwait(&signals, &received) != 0) {
  }
  // The rig's stop handlers before the unblock: a stop that comes now sets the flag the
  // node's loop reads instead of killing the process.
  InstallSignalHandlers();
  sigprocmask(SIG_UNBLOCK, &signals, nullptr);
  unsetenv("EMS_STANDBY");
  return received == SIGUSR1;
}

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

LcmNode::LcmNode(std::string name, const std::string& lcm_url, const std::string& bus_spec)
    : name_(std::move(name)), default_url_(lcm_url), bus_ports_(buses::Parse(bus_spec)) {
  Bus(channels::kProcessStatus);  // fails now, with the URL named, when LCM cannot open
  InstallSignalHandlers();
  status_.name = name_;
  status_.pid = static_cast<int32_t>(getpid());
  status_.episode_id = -1;
}

LcmNode::~LcmNode() = default;

lcm::LCM& LcmNode::Bus(const std::string& channel) {
  const auto port = bus_ports_.find(channel);
  const std::string url = port == bus_ports_.end() ? default_url_ : buses::WithPort(default_url_, port->second);
  auto& lcm = lcms_[url];
  if (!lcm) {
    lcm = std::make_unique<lcm::LCM>(url);
    if (!lcm->good()) {
      lcms_.erase(url);
      throw std::runtime_error("cannot open LCM at '" + url +
                               "' (for udpm:// a multicast route is needed: ip route add 224.0.0.0/4 dev lo)");
    }
  }
  return *lcm;
}

void LcmNode::AddRaw(const std::string& channel, std::function<void(const lcm::ReceiveBuffer*)> handler) {
  trampolines_.push_back(std::make_unique<Trampoline>(Trampoline{this, std::move(handler)}));
  lcm::LCM& bus = Bus(channel);
  bus.subscribe(channel, &Trampoline::Handle, trampolines_.back().get());
  if (std::find(receiving_.begin(), receiving_.end(), &bus) == receiving_.end()) receiving_.push_back(&bus);
}

void LcmNode::SubscribeRaw(const std::string& channel, std::function<void(const void* data, size_t size)> handler) {
  AddRaw(channel, [handler = std::move(handler)](const lcm::ReceiveBuffer* buffer) {
    handler(buffer->data, buffer->data_size);
  });
}

std::vector<int> LcmNode::ReceiveFilenos() const {
  std::vector<int> fds;
  for (lcm::LCM* bus : receiving_) fds.push_back(bus->getFileno());
  return fds;
}

void LcmNode::HandlePending() {
  for (lcm::LCM* bus : receiving_) {
    while (!stopping() && bus->handleTimeout(0) > 0) {
    }
  }
}

bool LcmNode::stopping() const { return stop_ || stop_requested != 0; }

void LcmNode::HandleFor(double timeout_s) {
  const int timeout_ms = std::max(0, static_cast<int>(timeout_s * 1000.0));
  if (receiving_.size() <= 1) {
    if (receiving_.empty()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(timeout_ms));
      return;
    }
    // handleTimeout, not select + handle: handle() blocks until a whole message is
    // assembled, which never happens when a fragment was lost.
    int handled = receiving_.front()->handleTimeout(timeout_ms);
    while (handled > 0 && !stopping()) handled = receiving_.front()->handleTimeout(0);
    return;
  }
  // Several buses: wait on all their notify pipes (LCM's receive threads write one when
  // a whole message is queued), then drain every bus that has something.
  std::vector<pollfd> fds;
  for (lcm::LCM* bus : receiving_) fds.push_back({bus->getFileno(), POLLIN, 0});
  if (poll(fds.data(), fds.size(), timeout_ms) <= 0) return;
  bool any = true;
  while (any && !stopping()) {
    any = false;
    for (lcm::LCM* bus : receiving_) {
      while (bus->handleTimeout(0) > 0 && !stopping()) any = true;
    }
  }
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
  Bus(channels::kProcessStatus).publish(channels::kProcessStatus, &status_);
}

void LcmNode::Log(const std::string& message) const {
  std::fprintf(stderr, "[%s] %s\n", name_.c_str(), message.c_str());
  std::fflush(stderr);
}

}  // namespace ems::procs
