#pragma once

#include <map>
#include <memory>
#include <string>

#include "learning/policy.h"
#include "learning/remote/websocket_config.h"

namespace ems::learning {

// Counts of a remote policy's calls, by outcome.
struct RemoteCallStats {
  int64_t calls = 0;
  int64_t answered = 0;
  std::map<std::string, int64_t> failures;  // RemoteFailureName -> count
  int64_t connects = 0;                     // successful connections (the first and every reconnect)
  double last_server_infer_ms = -1;         // server_timing.infer_ms of the last answer
};

// The `websocket` kind: forwards each observation to a policy server speaking openpi's
// websocket protocol and returns the first executable + redundant rows of its `actions`.
// Connects on the first Infer, not at construction (the launcher builds the policy to
// validate the config before any server need be up). Every failure — no server, a
// timeout, the server's error frame, a malformed or non-finite reply, too few rows —
// throws RemoteError naming it, counted in stats(); the next Infer reconnects, waiting
// reconnect_initial_s doubling to reconnect_max_s between failed connects (a call inside
// that wait fails at once, so a dead server never blocks the policy process).
class WebsocketPolicy : public Policy {
 public:
  // Throws std::invalid_argument naming a bad field of the settings.
  explicit WebsocketPolicy(const PolicyConfig& config);
  ~WebsocketPolicy() override;

  void StartEpisode(const EpisodeInfo& episode) override { episode_ = episode; }
  ActionChunk Infer(const Observation& observation) override;
  bool needs_images() const override { return true; }
  bool needs_sim_state() const override { return config_.websocket.rig_extras; }
  std::string description() const override;
  std::string status_detail() const override;

  const RemoteCallStats& stats() const { return stats_; }
  // The metadata of the current connection (empty before the first).
  const std::string& server_metadata() const { return server_metadata_; }

 private:
  void Connect();

  PolicyConfig config_;
  WebsocketUrl url_;
  EpisodeInfo episode_;
  struct Connection;
  std::unique_ptr<Connection> connection_;
  RemoteCallStats stats_;
  int failed_connects_in_a_row_ = 0;
  double next_connect_s_ = 0;  // steady-clock seconds before which no reconnect is tried
  std::string server_metadata_;
};

}  // namespace ems::learning
