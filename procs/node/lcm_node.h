#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "ems/process_status_t.hpp"
#include "lcmtypes/wire_check.h"

namespace ems::procs {

// Wall clock in microseconds since the Unix epoch.
int64_t WallTimeUs();
// Seconds on a monotonic clock (for timeouts).
double MonotonicS();

// The LCM plumbing every rig process shares: one lcm::LCM, typed subscriptions that
// decode inside a guard (undecodable payloads and wrong fingerprints are counted and
// skipped; an exception from a handler is counted and logged, never thrown into
// LCM's C code), a 2 Hz PROCESS_STATUS heartbeat, and a loop that stops on
// SIGINT/SIGTERM.
class LcmNode {
 public:
  // Throws std::runtime_error when the URL cannot be opened (e.g. no multicast route).
  LcmNode(std::string name, const std::string& lcm_url);
  ~LcmNode();
  LcmNode(const LcmNode&) = delete;
  LcmNode& operator=(const LcmNode&) = delete;

  template <typename Message>
  void Subscribe(const std::string& channel, std::function<void(const Message&)> handler) {
    AddRaw(channel, [this, handler = std::move(handler)](const lcm::ReceiveBuffer* buffer) {
      Message message;
      // Lengths first: LCM 1.3's decoders trust them (one forged datagram could crash us).
      if (!lcmtypes::WireLengthsFit(Message::getTypeName(), static_cast<const uint8_t*>(buffer->data),
                                    buffer->data_size) ||
          message.decode(buffer->data, 0, static_cast<int>(buffer->data_size)) < 0) {
        ++status_.bad_messages;
        return;
      }
      handler(message);
    });
  }

  template <typename Message>
  void Publish(const std::string& channel, const Message& message) {
    lcm_.publish(channel, &message);
  }

  // Handles messages until Stop() or a signal; `periodic` runs at least every
  // `period_s` (and after every handled message burst).
  void Run(const std::function<void()>& periodic, double period_s);
  // Handles what is pending, waiting at most `timeout_s`.
  void HandleFor(double timeout_s);
  void Stop() { stop_ = true; }
  bool stopping() const;

  // Counters reported in the heartbeat.
  process_status_t& status() { return status_; }
  const std::string& name() const { return name_; }
  void PublishStatus();
  // Prints to stderr with the process name (processes' stderr goes to the run folder).
  void Log(const std::string& message) const;

 private:
  void AddRaw(const std::string& channel, std::function<void(const lcm::ReceiveBuffer*)> handler);

  struct Trampoline;
  std::string name_;
  lcm::LCM lcm_;
  std::vector<std::unique_ptr<Trampoline>> trampolines_;
  process_status_t status_{};
  bool stop_ = false;
  double last_status_s_ = 0.0;
};

}  // namespace ems::procs
