#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "ems/process_status_t.hpp"
#include "lcmtypes/finite.h"
#include "lcmtypes/wire_check.h"

namespace ems::procs {

// Wall clock in microseconds since the Unix epoch.
int64_t WallTimeUs();
// Seconds on a monotonic clock (for timeouts).
double MonotonicS();

// A hot standby (the supervisor starts one beside a process whose restart policy asks
// for it, with EMS_STANDBY=1 in its environment) calls this once its slow start-up work
// is done (LibTorch loaded, the model read) and before it opens LCM: it waits, unheard,
// until the supervisor promotes it (SIGUSR1) when the active process dies. Returns
// true at once for an ordinary start or on promotion, false when the standby is told to
// stop instead (SIGINT, SIGTERM): the process then exits 0 without joining the rig.
bool AwaitPromotionIfStandby();
// The signals a standby waits for (SIGUSR1: promoted; SIGINT, SIGTERM: stop), blocked in
// the calling thread; the supervisor blocks them in a standby's child before exec.
void BlockStandbySignals();

// The LCM plumbing every rig process shares: an lcm::LCM per bus, typed subscriptions
// that decode inside a guard (undecodable payloads, wrong fingerprints and non-finite
// states or actions are counted and skipped; an exception from a handler is counted and logged, never thrown into
// LCM's C code), a 2 Hz PROCESS_STATUS heartbeat, and a loop that stops on
// SIGINT/SIGTERM.
// Buses (lcmtypes/buses.h): a channel named in `bus_spec` ("CH=PORT,...", the --lcm-buses
// flag every rig process takes) travels on its own port of the run's multicast group,
// so only its subscribers (and its logger) receive it; every other channel on `lcm_url`. An lcm::LCM is opened for a
// bus when the process first subscribes or publishes there, and only subscribed ones get a receive thread.
class LcmNode {
 public:
  // Throws std::runtime_error when a URL cannot be opened (e.g. no multicast route),
  // std::invalid_argument for a malformed `buses` spec.
  LcmNode(std::string name, const std::string& lcm_url, const std::string& bus_spec = "");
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
      if (!lcmtypes::MessageFinite(message)) {  // a NaN state or action: refused, never handled
        ++(lcmtypes::kCarriesActions<Message> ? status_.rejected_actions : status_.bad_messages);
        return;
      }
      handler(message);
    });
  }

  template <typename Message>
  void Publish(const std::string& channel, const Message& message) {
    Bus(channel).publish(channel, &message);
  }

  // Datagrams as they arrive, undecoded and unchecked, and published as given: for a
  // relay that forwards what it hears (procs/nodes/relay_node.cc).
  void SubscribeRaw(const std::string& channel, std::function<void(const void* data, size_t size)> handler);
  void PublishRaw(const std::string& channel, const void* data, size_t size) {
    Bus(channel).publish(channel, data, static_cast<unsigned int>(size));
  }

  // For a process that waits on several nodes at once: the descriptors that turn
  // readable when a message is queued on one of this node's subscribed buses, and a
  // drain of everything queued, without waiting.
  std::vector<int> ReceiveFilenos() const;
  void HandlePending();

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

  // The lcm::LCM that carries `channel` (opened on first use).
  lcm::LCM& Bus(const std::string& channel);

  struct Trampoline;
  std::string name_;
  std::string default_url_;
  std::map<std::string, int> bus_ports_;                   // channel -> port, from --lcm-buses
  std::map<std::string, std::unique_ptr<lcm::LCM>> lcms_;  // by URL
  std::vector<lcm::LCM*> receiving_;                       // the ones with subscriptions
  std::vector<std::unique_ptr<Trampoline>> trampolines_;
  process_status_t status_{};
  bool stop_ = false;
  double last_status_s_ = 0.0;
};

}  // namespace ems::procs
