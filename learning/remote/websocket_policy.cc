#include "learning/remote/websocket_policy.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "learning/remote/openpi_protocol.h"
#include "learning/remote/websocket_connection.h"

namespace ems::learning {
namespace {

double NowS() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

}  // namespace

struct WebsocketPolicy::Connection {
  explicit Connection(const WebsocketUrl& url, double timeout_s) : socket(url, timeout_s) {}
  WebsocketConnection socket;
};

WebsocketPolicy::WebsocketPolicy(const PolicyConfig& config) : config_(config) {
  ValidateWebsocketConfig(config_.websocket);
  url_ = ParseWebsocketUrl(config_.websocket.url);
  if (config_.executable_actions < 1) throw std::invalid_argument("websocket: executable must be at least 1");
  if (config_.redundant_actions < 0) throw std::invalid_argument("websocket: redundant must be >= 0");
}

WebsocketPolicy::~WebsocketPolicy() = default;

void WebsocketPolicy::Connect() {
  const double now = NowS();
  if (now < next_connect_s_) {
    throw RemoteError(RemoteFailure::kConnect, config_.websocket.url + ": not connected; the next attempt is in " +
                                                   std::to_string(next_connect_s_ - now) + " s (back-off)");
  }
  try {
    connection_ = std::make_unique<Connection>(url_, config_.websocket.connect_timeout_s);
  } catch (const RemoteError&) {
    ++failed_connects_in_a_row_;
    const double wait_s = std::min(config_.websocket.reconnect_max_s, config_.websocket.reconnect_initial_s *
                                                                          std::pow(2.0, failed_connects_in_a_row_ - 1));
    next_connect_s_ = NowS() + wait_s;
    throw;
  }
  failed_connects_in_a_row_ = 0;
  ++stats_.connects;
  // The metadata must be a map; its content is the server's business (shown, not used).
  try {
    server_metadata_ = DecodeMetadata(connection_->socket.metadata()).dump();
  } catch (const ProtocolError& error) {
    connection_.reset();
    throw RemoteError(RemoteFailure::kMalformed, config_.websocket.url + ": " + error.what());
  }
}

ActionChunk WebsocketPolicy::Infer(const Observation& observation) {
  ++stats_.calls;
  try {
    // Encoding first: an observation without a configured view is the rig's error, not
    // the server's, and must not cost a connection.
    const std::string request = EncodeObservationRequest(config_.websocket, observation, episode_);
    if (!connection_) Connect();
    std::string reply;
    try {
      reply = connection_->socket.Call(request, config_.websocket.request_timeout_s);
    } catch (const RemoteError&) {
      connection_.reset();  // the stream may be out of step with the requests: start afresh
      throw;
    }
    PolicyReply parsed;
    try {
      parsed = DecodePolicyReply(reply);
    } catch (const ProtocolError& error) {
      throw RemoteError(RemoteFailure::kMalformed, config_.websocket.url + ": " + error.what());
    }
    const int wanted = config_.executable_actions + config_.redundant_actions;
    if (parsed.columns != 7 || parsed.rows < wanted) {
      throw RemoteError(RemoteFailure::kMalformed, config_.websocket.url + ": 'actions' has shape [" +
                                                       std::to_string(parsed.rows) + ", " +
                                                       std::to_string(parsed.columns) + "], expected at least " +
                                                       std::to_string(wanted) + " rows (executable + redundant) of 7");
    }
    ActionChunk chunk;
    chunk.action_dim = 7;
    chunk.num_executable = config_.executable_actions;
    chunk.values.assign(parsed.actions.begin(), parsed.actions.begin() + static_cast<size_t>(wanted) * 7);
    // As the in-process kinds: the host clamps to the action space.
    for (float& value : chunk.values) value = std::clamp(value, -1.0f, 1.0f);
    stats_.last_server_infer_ms = parsed.infer_ms;
    ++stats_.answered;
    return chunk;
  } catch (const RemoteError& error) {
    ++stats_.failures[RemoteFailureName(error.failure())];
    throw;
  }
}

std::string WebsocketPolicy::description() const {
  return "websocket " + config_.websocket.url + ", chunk " + std::to_string(config_.executable_actions) + "+" +
         std::to_string(config_.redundant_actions);
}

std::string WebsocketPolicy::status_detail() const {
  std::string detail = "remote_calls=" + std::to_string(stats_.calls) + " answered=" + std::to_string(stats_.answered) +
                       " connects=" + std::to_string(stats_.connects);
  for (const auto& [failure, count] : stats_.failures) detail += " " + failure + "=" + std::to_string(count);
  return detail;
}

}  // namespace ems::learning
