// SPDX-License-Identifier: MIT
#pragma once
// Reference receiver: the server side of the upload protocol
// (docs/protocol.md). Accepts TCP connections, decodes frames, stores
// uploads through a FileStore (DIR/<session>/<file>, atomic, idempotent) and
// answers each frame with an ACK or an ERROR reply. After an error in a
// frame header (bad magic, version, type, reserved bytes, body too large)
// the stream cannot be resynchronised: the receiver sends the error, stops
// reading frames, discards what the client still sends for a moment (so
// the client sees the reply rather than a reset) and closes. After an error
// in a frame body the connection stays usable.
//
// Threading: runs on an asio::io_context the caller owns and runs on ONE
// thread (the coroutines share sockets without a strand). The callbacks are
// called on that thread. The constructor binds and listens
// (throws std::system_error when it cannot); start() begins accepting;
// stop() may be called from any thread: it closes the listening socket and
// every connection, after which io_context::run() returns once nothing else
// is queued. The io_context must outlive the Receiver's pending work; the
// Receiver object itself may be destroyed at any time (its state is shared
// with the running coroutines).
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "daemon/net/file_store.hpp"
#include "daemon/net/protocol.hpp"

namespace asio {
class io_context;
}

namespace wandrec::net {

struct StoredEvent {
  std::string session_id;
  std::string name;
  std::filesystem::path path;
  std::uint64_t size = 0;
  Sha256 sha256{};
  bool duplicate = false;  // identical resend: nothing was written
  std::string peer;        // "address:port"
};

struct RejectedEvent {
  ErrorReply reply;  // as sent to the client
  std::string peer;
};

struct ReceiverConfig {
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;  // 0 = ephemeral (see Receiver::port())
  std::filesystem::path dir;
  std::uint64_t max_payload = kDefaultMaxPayload;
  Validator validator;                                // empty = accept every well-formed file
  std::chrono::milliseconds idle_timeout{60000};      // closes a connection idle between frames
  std::chrono::milliseconds io_timeout{10000};        // longest pause within a frame
  std::function<void(const StoredEvent&)> on_stored;  // stored or found stored, before the ACK
  std::function<void(const StoredEvent&)> on_acked;   // after its ACK was written
  std::function<void(const RejectedEvent&)> on_rejected;
  // Fault injection for tests: called after a file is stored (or found
  // already stored), before the ACK is sent; returning false closes the
  // connection without acking, as if the ACK had been lost.
  std::function<bool(const StoredEvent&)> before_ack;
};

class Receiver {
 public:
  Receiver(asio::io_context& io, ReceiverConfig config);
  ~Receiver();  // stop()
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;

  void start();
  void stop();
  std::uint16_t port() const;   // the bound port
  std::string address() const;  // the bound address

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace wandrec::net
