#include "learning/remote/websocket_connection.h"

#include <chrono>
#include <functional>

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

namespace ems::learning {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

const char* RemoteFailureName(RemoteFailure failure) {
  switch (failure) {
    case RemoteFailure::kConnect:
      return "connect";
    case RemoteFailure::kTimeout:
      return "timeout";
    case RemoteFailure::kServerError:
      return "server_error";
    case RemoteFailure::kClosed:
      return "closed";
    case RemoteFailure::kMalformed:
      return "malformed";
  }
  return "unknown";
}

namespace {
// A reply larger than this is refused (openpi sets no limit; a chunk of actions is KBs).
constexpr size_t kMaxMessageBytes = size_t{256} << 20;
}  // namespace

struct WebsocketConnection::Impl {
  net::io_context io;
  websocket::stream<beast::tcp_stream> ws{io};
  bool broken = false;

  // Runs one asynchronous operation started by `start` (which must call its argument
  // on completion) for at most timeout_s; on expiry closes the socket, lets the aborted
  // handler run, and throws a timeout naming `what`.
  void Await(const std::string& what, double timeout_s,
             const std::function<void(std::function<void(beast::error_code)>)>& start, RemoteFailure on_error) {
    bool done = false;
    beast::error_code result;
    start([&](beast::error_code error) {
      done = true;
      result = error;
    });
    io.restart();
    io.run_for(std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(timeout_s)));
    if (!done) {
      broken = true;
      beast::error_code ignored;
      beast::get_lowest_layer(ws).socket().close(ignored);
      io.restart();
      io.run();
      char seconds[32];
      std::snprintf(seconds, sizeof(seconds), "%.3g", timeout_s);
      throw RemoteError(RemoteFailure::kTimeout, what + ": no answer within " + seconds + " s");
    }
    if (result) {
      broken = true;
      if (result == websocket::error::closed) {
        const websocket::close_reason& reason = ws.reason();
        throw RemoteError(
            reason.code == websocket::close_code::internal_error ? RemoteFailure::kServerError : RemoteFailure::kClosed,
            what + ": the server closed the connection (code " + std::to_string(reason.code) +
                (reason.reason.empty() ? "" : ", " + std::string(reason.reason.c_str())) + ")");
      }
      throw RemoteError(on_error, what + ": " + result.message());
    }
  }

  // The next message; a text frame is the server's error report (openpi sends its
  // traceback, then closes with 1011).
  std::string Read(const std::string& what, double timeout_s, RemoteFailure on_error) {
    beast::flat_buffer buffer;
    Await(
        what, timeout_s, [&](auto done) { ws.async_read(buffer, [done](beast::error_code e, size_t) { done(e); }); },
        on_error);
    std::string message = beast::buffers_to_string(buffer.data());
    if (ws.got_text()) {
      broken = true;
      throw RemoteError(RemoteFailure::kServerError, what + ": the server reported an error: " + message);
    }
    return message;
  }
};

WebsocketConnection::WebsocketConnection(const WebsocketUrl& url, double timeout_s) : impl_(std::make_unique<Impl>()) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  auto remaining = [&]() {
    return std::max(1e-3, std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count());
  };
  const std::string where = "ws://" + url.host + ":" + url.port + url.path;
  tcp::resolver resolver(impl_->io);
  beast::error_code error;
  // Numeric hosts and /etc/hosts names resolve without the network.
  const tcp::resolver::results_type endpoints = resolver.resolve(url.host, url.port, error);
  if (error) throw RemoteError(RemoteFailure::kConnect, where + ": cannot resolve: " + error.message());
  impl_->Await(
      where + " connect", remaining(),
      [&](auto done) {
        beast::get_lowest_layer(impl_->ws).async_connect(
            endpoints, [done](beast::error_code e, const tcp::endpoint&) { done(e); });
      },
      RemoteFailure::kConnect);
  beast::get_lowest_layer(impl_->ws).socket().set_option(tcp::no_delay(true), error);
  impl_->ws.read_message_max(kMaxMessageBytes);
  impl_->ws.binary(true);
  impl_->Await(
      where + " handshake", remaining(),
      [&](auto done) {
        impl_->ws.async_handshake(url.host + ":" + url.port, url.path, [done](beast::error_code e) { done(e); });
      },
      RemoteFailure::kConnect);
  metadata_ = impl_->Read(where + " metadata", remaining(), RemoteFailure::kConnect);
}

WebsocketConnection::~WebsocketConnection() {
  if (!impl_->broken) {
    // A polite close, but never a wait: the server may be gone.
    try {
      impl_->Await(
          "close", 0.2,
          [&](auto done) {
            impl_->ws.async_close(websocket::close_code::normal, [done](beast::error_code e) { done(e); });
          },
          RemoteFailure::kClosed);
    } catch (const RemoteError&) {
    }
  }
}

std::string WebsocketConnection::Call(const std::string& request, double timeout_s) {
  if (impl_->broken) throw RemoteError(RemoteFailure::kClosed, "the connection is broken");
  const auto start = std::chrono::steady_clock::now();
  impl_->Await(
      "request", timeout_s,
      [&](auto done) { impl_->ws.async_write(net::buffer(request), [done](beast::error_code e, size_t) { done(e); }); },
      RemoteFailure::kClosed);
  const double left = timeout_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return impl_->Read("reply", std::max(1e-3, left), RemoteFailure::kClosed);
}

}  // namespace ems::learning
