#include "learning/remote/policy_server.h"

#include <chrono>
#include <cstdio>
#include <mutex>
#include <system_error>
#include <thread>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "learning/remote/openpi_protocol.h"

namespace ems::learning {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

constexpr size_t kMaxRequestBytes = size_t{256} << 20;

double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The one policy behind every connection, and the episode it is in.
class SharedPolicy {
 public:
  SharedPolicy(std::unique_ptr<Policy> policy, WebsocketPolicyConfig layout)
      : policy_(std::move(policy)), layout_(std::move(layout)) {}

  // Decodes, starts an episode when the request belongs to a new one, infers.
  ActionChunk Answer(const std::string& request, double* infer_ms) {
    DecodedRequest decoded = DecodeObservationRequest(layout_, request);
    std::lock_guard<std::mutex> lock(mutex_);
    const std::string episode_key = decoded.has_episode_id ? "id " + std::to_string(decoded.episode.episode_id)
                                                           : "prompt " + decoded.episode.instruction;
    if (policy_->needs_sim_state() && decoded.observation.sim_qpos.empty()) {
      throw ProtocolError(
          "this server hosts a planner that needs the rig's privileged sim state (ems/sim_qpos, ems/sim_qvel): "
          "set websocket.rig_extras: true in the client");
    }
    if (episode_key != episode_key_) {
      policy_->StartEpisode(decoded.episode);
      episode_key_ = episode_key;
      calls_in_episode_ = 0;
    }
    if (!decoded.has_episode_id) decoded.observation.tick = calls_in_episode_;
    ++calls_in_episode_;
    const auto start = std::chrono::steady_clock::now();
    ActionChunk chunk = policy_->Infer(decoded.observation);
    *infer_ms = MillisecondsSince(start);
    const std::string problem = ValidateChunk(chunk, chunk.action_dim);
    if (!problem.empty()) throw std::runtime_error("the policy produced a bad chunk: " + problem);
    return chunk;
  }

 private:
  std::mutex mutex_;
  std::unique_ptr<Policy> policy_;
  WebsocketPolicyConfig layout_;
  std::string episode_key_;
  int calls_in_episode_ = 0;
};

void AnswerHttp(tcp::socket& socket, const http::request<http::string_body>& request) {
  const bool health = request.method() == http::verb::get && request.target() == "/healthz";
  http::response<http::string_body> response{health ? http::status::ok : http::status::not_found, request.version()};
  response.set(http::field::content_type, "text/plain");
  response.body() = health ? "OK\n" : "not found: this is a websocket policy server (GET /healthz)\n";
  response.keep_alive(false);
  response.prepare_payload();
  beast::error_code error;
  http::write(socket, response, error);
  socket.shutdown(tcp::socket::shutdown_both, error);
}

void ServeConnection(tcp::socket socket, SharedPolicy& policy, const std::string& metadata) {
  beast::error_code error;
  beast::flat_buffer buffer;
  http::request<http::string_body> request;
  http::read(socket, buffer, request, error);
  if (error) return;
  if (!websocket::is_upgrade(request)) return AnswerHttp(socket, request);
  websocket::stream<tcp::socket> ws(std::move(socket));
  ws.read_message_max(kMaxRequestBytes);
  ws.accept(request, error);
  if (error) return;
  ws.binary(true);
  ws.write(net::buffer(metadata), error);
  double prev_total_ms = -1;
  while (!error) {
    beast::flat_buffer message;
    ws.read(message, error);
    if (error) return;  // closed by the client, or gone
    const auto start = std::chrono::steady_clock::now();
    std::string reply;
    try {
      if (ws.got_text()) throw ProtocolError("expected a binary msgpack frame, got a text frame");
      double infer_ms = 0;
      const ActionChunk chunk = policy.Answer(beast::buffers_to_string(message.data()), &infer_ms);
      reply = EncodePolicyReply(chunk, infer_ms, prev_total_ms);
    } catch (const std::exception& failure) {
      // openpi's answer to a failed request: the error as text, then close 1011.
      const std::string text = std::string("ems serve: ") + failure.what();
      std::fprintf(stderr, "%s\n", text.c_str());
      ws.text(true);
      ws.write(net::buffer(text), error);
      ws.close(websocket::close_reason(websocket::close_code::internal_error, "Internal server error"), error);
      return;
    }
    ws.write(net::buffer(reply), error);
    prev_total_ms = MillisecondsSince(start);
  }
}

}  // namespace

void RunPolicyServer(std::unique_ptr<Policy> policy, const PolicyServerConfig& config,
                     const std::function<void(int port)>& on_listening) {
  ValidateWebsocketConfig(config.layout);
  SharedPolicy shared(std::move(policy), config.layout);
  const std::string metadata = EncodeMetadata(config.metadata);
  net::io_context io;
  tcp::acceptor acceptor(io);
  beast::error_code error;
  // Loopback only: the server has no authentication.
  const tcp::endpoint endpoint(net::ip::make_address("127.0.0.1"), static_cast<unsigned short>(config.port));
  acceptor.open(endpoint.protocol(), error);
  if (!error) acceptor.set_option(net::socket_base::reuse_address(true), error);
  if (!error) acceptor.bind(endpoint, error);
  if (!error) acceptor.listen(net::socket_base::max_listen_connections, error);
  if (error) {
    throw std::runtime_error("cannot listen on 127.0.0.1:" + std::to_string(config.port) + ": " + error.message());
  }
  on_listening(acceptor.local_endpoint().port());
  for (;;) {
    tcp::socket socket(io);
    acceptor.accept(socket, error);
    if (error) continue;
    socket.set_option(tcp::no_delay(true), error);
    try {
      std::thread(ServeConnection, std::move(socket), std::ref(shared), std::cref(metadata)).detach();
    } catch (const std::system_error& failure) {  // out of threads: refuse this client, serve on
      std::fprintf(stderr, "ems serve: cannot serve a connection: %s\n", failure.what());
    }
  }
}

}  // namespace ems::learning
