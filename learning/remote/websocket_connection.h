#pragma once

#include <memory>
#include <stdexcept>
#include <string>

#include "learning/remote/websocket_config.h"

namespace ems::learning {

// Why a remote call failed; each is counted apart by the websocket policy.
enum class RemoteFailure {
  kConnect,      // no TCP connection, handshake refused, or no metadata
  kTimeout,      // no answer within the deadline
  kServerError,  // a text frame (the server's traceback) and/or a close frame
  kClosed,       // the connection dropped
  kMalformed,    // an answer that is not the protocol's
};
const char* RemoteFailureName(RemoteFailure failure);

class RemoteError : public std::runtime_error {
 public:
  RemoteError(RemoteFailure failure, const std::string& message) : std::runtime_error(message), failure_(failure) {}
  RemoteFailure failure() const { return failure_; }

 private:
  RemoteFailure failure_;
};

// One blocking websocket client connection (Boost.Beast) with a deadline on every
// operation: an expired deadline closes the socket, so nothing waits longer than asked.
// Binary frames, no compression. Not thread-safe; not copyable.
class WebsocketConnection {
 public:
  // Connects, handshakes and reads the server's first message (its metadata) within
  // timeout_s. Throws RemoteError.
  WebsocketConnection(const WebsocketUrl& url, double timeout_s);
  ~WebsocketConnection();
  WebsocketConnection(const WebsocketConnection&) = delete;
  WebsocketConnection& operator=(const WebsocketConnection&) = delete;

  const std::string& metadata() const { return metadata_; }
  // Sends one binary message and returns the next binary message within timeout_s.
  // Throws RemoteError; after any error the connection is unusable.
  std::string Call(const std::string& request, double timeout_s);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string metadata_;
};

}  // namespace ems::learning
