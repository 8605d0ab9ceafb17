// relay: the network between two hosts. Forwards named channels from one LCM URL (the
// rig's, side A) to another (a remote process's, side B) and others back, each datagram
// delayed, jittered, dropped, duplicated or reordered by a seeded impairment model
// (procs/runtime/node/impairment.h), since the kernel here has no netem. The launcher puts one
// in front of a policy whose experiment entry has `processes.<policy>.network`.
#include <poll.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "procs/runtime/flags.h"
#include "procs/runtime/node/impairment.h"
#include "procs/runtime/node/lcm_node.h"
#include "procs/runtime/node/process_config.h"

namespace ems::procs {
namespace {

constexpr const char* kUsage =
    R"(usage: ems_relay --lcm-url URL_A [--lcm-buses CH=PORT,...] --remote-url URL_B [--remote-buses CH=PORT,...]
                 --config FILE [--name NAME] [--print-config]

FILE: the relay's section as the launcher resolves it (the run folder's
config/<policy>_link.json; procs/runtime/node/process_config.h, RelayProcessConfig):
to_remote, from_remote (channel lists), link {delay_ms, jitter_ms, loss, duplicate,
reorder, reorder_extra_ms, seed}, stats (a file).
--print-config prints the defaults of that section as JSON (a file to start from).

Forwards every datagram of the to_remote channels heard on side A (--lcm-url, with its
buses) to side B (--remote-url, with its buses), and of the from_remote channels from
B to A, each after the link's impairment: a one-way delay D ms plus a normal jitter of
std J ms (never negative), lost with probability P, delivered twice with probability P
(duplicate), held back R ms more with probability P (reorder), so that later ones
overtake it. The fate of the k-th datagram of a channel in one direction depends only
on seed, the direction, the channel and k. The two channel lists must not share a
channel (the relay would hear its own output). Counters per direction and channel go
to stats (JSON, rewritten with every heartbeat and at exit; in_flight: copies still queued
when it was written, which a stopping relay drops) and, summed, to the relay's
PROCESS_STATUS detail on side A.
)";

struct Counters {
  long long received = 0, delivered = 0, lost = 0, duplicated = 0, reordered = 0;
  long long in_flight = 0;  // copies queued, not yet due (dropped if the relay stops)
  double delay_ms_sum = 0;
};

struct Pending {
  double due_s;
  uint64_t order;  // ties keep arrival order
  bool to_remote;
  std::string channel;
  std::vector<uint8_t> data;
  bool operator>(const Pending& other) const {
    return due_s != other.due_s ? due_s > other.due_s : order > other.order;
  }
};

class Relay {
 public:
  Relay(LcmNode& near, LcmNode& far, ImpairmentConfig impairment, std::string stats_path)
      : near_(near), far_(far), impairment_(impairment), stats_path_(std::move(stats_path)) {}

  void Forward(const std::vector<std::string>& channels, bool to_remote) {
    LcmNode& from = to_remote ? near_ : far_;
    for (const std::string& channel : channels) {
      from.SubscribeRaw(channel, [this, channel, to_remote](const void* data, size_t size) {
        OnDatagram(channel, to_remote, static_cast<const uint8_t*>(data), size);
      });
    }
  }

  void Run() {
    std::vector<pollfd> fds;
    for (LcmNode* node : {&near_, &far_}) {
      for (const int fd : node->ReceiveFilenos()) fds.push_back({fd, POLLIN, 0});
    }
    double last_stats_s = 0;
    while (!near_.stopping()) {
      const double now = MonotonicS();
      double wait_ms = 100;
      if (!queue_.empty()) wait_ms = std::min(wait_ms, std::max(0.0, 1000.0 * (queue_.top().due_s - now)));
      for (pollfd& fd : fds) fd.revents = 0;
      if (poll(fds.data(), fds.size(), static_cast<int>(std::ceil(wait_ms))) > 0) {
        near_.HandlePending();
        far_.HandlePending();
      }
      Release(MonotonicS());
      if (MonotonicS() - last_stats_s >= 0.5) {  // the rig's 2 Hz heartbeat
        last_stats_s = MonotonicS();
        Report();
      }
    }
    Report();
  }

 private:
  void OnDatagram(const std::string& channel, bool to_remote, const uint8_t* data, size_t size) {
    const std::string link = to_remote ? "to_remote" : "from_remote";
    Counters& c = counters_[link][channel];
    const ImpairmentFate fate = FateOf(impairment_, link, channel, static_cast<uint64_t>(c.received));
    ++c.received;
    c.lost += fate.lost ? 1 : 0;
    c.duplicated += fate.duplicated ? 1 : 0;
    c.reordered += fate.reordered;
    const double now = MonotonicS();
    for (const double delay_ms : fate.delays_ms) {
      c.delay_ms_sum += delay_ms;
      ++c.in_flight;
      queue_.push(
          {now + delay_ms / 1000.0, next_order_++, to_remote, channel, std::vector<uint8_t>(data, data + size)});
    }
    Release(now);  // a zero delay goes out at once
  }

  void Release(double now) {
    while (!queue_.empty() && queue_.top().due_s <= now) {
      const Pending& next = queue_.top();
      (next.to_remote ? far_ : near_).PublishRaw(next.channel, next.data.data(), next.data.size());
      Counters& c = counters_[next.to_remote ? "to_remote" : "from_remote"][next.channel];
      ++c.delivered;
      --c.in_flight;
      queue_.pop();
    }
  }

  void Report() {
    nlohmann::json stats = nlohmann::json::object();
    Counters total;
    for (const auto& [link, by_channel] : counters_) {
      for (const auto& [channel, c] : by_channel) {
        const long long copies = c.received - c.lost + c.duplicated;
        stats[link][channel] = {{"received", c.received},
                                {"delivered", c.delivered},
                                {"lost", c.lost},
                                {"duplicated", c.duplicated},
                                {"reordered", c.reordered},
                                {"in_flight", c.in_flight},
                                {"mean_delay_ms", copies > 0 ? c.delay_ms_sum / copies : 0.0}};
        total.received += c.received;
        total.delivered += c.delivered;
        total.lost += c.lost;
        total.duplicated += c.duplicated;
        total.reordered += c.reordered;
      }
    }
    near_.status().detail =
        "received=" + std::to_string(total.received) + " delivered=" + std::to_string(total.delivered) +
        " lost=" + std::to_string(total.lost) + " duplicated=" + std::to_string(total.duplicated) +
        " reordered=" + std::to_string(total.reordered) + " pending=" + std::to_string(queue_.size());
    near_.PublishStatus();
    if (stats_path_.empty()) return;
    const std::string temporary = stats_path_ + ".tmp";
    std::ofstream(temporary) << stats.dump(1) << "\n";
    std::rename(temporary.c_str(), stats_path_.c_str());
  }

  LcmNode& near_;
  LcmNode& far_;
  ImpairmentConfig impairment_;
  std::string stats_path_;
  std::map<std::string, std::map<std::string, Counters>> counters_;  // link -> channel
  std::priority_queue<Pending, std::vector<Pending>, std::greater<Pending>> queue_;
  uint64_t next_order_ = 0;
};

}  // namespace
}  // namespace ems::procs

int main(int argc, char** argv) {
  using namespace ems::procs;
  return ems::procs::RunMain("ems_relay", [&] {
    Flags flags(argc, argv, kUsage, {"lcm-url", "lcm-buses", "remote-url", "remote-buses", "config", "name"},
                {"print-config"});
    const auto settings_or_none = NodeSettings<RelayProcessConfig>(flags, true);
    if (!settings_or_none) return 0;
    const RelayProcessConfig& settings = *settings_or_none;
    ValidateImpairment(settings.link);
    const std::vector<std::string>& to_remote = settings.to_remote;
    const std::vector<std::string>& from_remote = settings.from_remote;
    if (to_remote.empty() && from_remote.empty()) throw std::invalid_argument("name channels in to_remote/from_remote");
    for (const std::string& channel : to_remote) {
      if (std::find(from_remote.begin(), from_remote.end(), channel) != from_remote.end()) {
        throw std::invalid_argument("channel " + channel + " is in both to_remote and from_remote");
      }
    }
    if (!flags.Has("lcm-url") || !flags.Has("remote-url"))
      throw std::invalid_argument("--lcm-url and --remote-url are required");
    if (flags.Get("lcm-url", "") == flags.Get("remote-url", "")) {
      throw std::invalid_argument("--remote-url must differ from --lcm-url (the relay would hear its own output)");
    }
    LcmNode near(flags.Get("name", "relay"), flags.Get("lcm-url", ""), flags.Get("lcm-buses", ""));
    LcmNode far(flags.Get("name", "relay") + "@remote", flags.Get("remote-url", ""), flags.Get("remote-buses", ""));
    Relay relay(near, far, settings.link, settings.stats);
    relay.Forward(to_remote, true);
    relay.Forward(from_remote, false);
    relay.Run();
    return 0;
  });
}
