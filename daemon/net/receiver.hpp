// SPDX-License-Identifier: MIT
#pragma once
// Reference receiver: the server side of the upload protocol
// (docs/protocol.md). Accepts TCP connections, does the TLS handshake
// (mutual TLS 1.3: the client's certificate must come from the CA of
// `tls.ca_file`; its CN names the client), decodes frames, streams each
// payload into a FileStore (DIR/<client>/<session>/<file>, atomic,
// idempotent) and answers each frame with an ACK or an ERROR reply. After
// an error in a frame header (bad magic, version, type, reserved bytes,
// body too large) the stream cannot be resynchronised: the receiver sends
// the error, stops reading frames, discards what the client still sends for
// a moment (so the client sees the reply rather than a reset) and closes.
// After an error in a frame body the connection stays usable.
//
// Limits against hostile clients: at most `max_connections` at a time
// (more are closed at once); a TLS handshake and the fields of a frame must
// arrive within `io_timeout`; a payload within io_timeout + size / min_rate;
// between frames a connection may idle for `idle_timeout`; and no
// connection lives longer than `connection_timeout`. These deadlines are
// absolute: bytes trickling in do not extend them. Memory per connection is
// one 64 KiB buffer; payloads go to temporary files. When accept() fails
// (out of file descriptors) the receiver waits before trying again (50 ms
// doubling to 1 s) and logs such errors at most once a second.
//
// Threading: runs on an asio::io_context the caller owns and runs on ONE
// thread (the coroutines share sockets without a strand). The callbacks are
// called on that thread. The constructor loads the TLS files, binds and
// listens (throws std::system_error when it cannot bind, std::runtime_error
// for TLS files or plaintext on a non-loopback address); start() begins
// accepting; stop() may be called from any thread: it closes the listening
// socket and every connection, after which io_context::run() returns once
// nothing else is queued. The io_context must outlive the Receiver's
// pending work; the Receiver object itself may be destroyed at any time
// (its state is shared with the running coroutines). Logs through spdlog's
// default logger.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

#include "daemon/net/file_store.hpp"
#include "daemon/net/protocol.hpp"
#include "daemon/net/tls.hpp"

namespace asio {
class io_context;
}

namespace wandrec::net {

struct StoredEvent {
  // The certificate's CN; without TLS the name of the connection's HELLO,
  // kPlaintextClient when it sent none.
  std::string client;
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

// The client directory of connections without TLS (insecure_plaintext)
// that did not name themselves in a HELLO.
inline constexpr const char* kPlaintextClient = "plaintext";

struct ReceiverConfig {
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;  // 0 = ephemeral (see Receiver::port())
  std::filesystem::path dir;
  std::uint64_t max_payload = kDefaultMaxPayload;
  Validator validator;  // empty = accept every well-formed file
  TlsSettings tls;      // CA, the receiver's certificate and key (or insecure_plaintext)
  std::chrono::milliseconds idle_timeout{60000};      // longest wait for the next frame
  std::chrono::milliseconds io_timeout{10000};        // TLS handshake; fields of a frame; a reply
  std::uint64_t min_rate = std::uint64_t{32} * 1024;  // bytes/s a payload arrives at, on average
  std::chrono::milliseconds connection_timeout{900000};  // whole life of a connection
  std::size_t max_connections = 64;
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

  struct Stats {
    std::uint64_t accepted = 0;       // connections accepted and served
    std::uint64_t over_limit = 0;     // closed at once: max_connections reached
    std::uint64_t accept_errors = 0;  // failed accept() calls
    std::uint64_t refused_tls = 0;  // failed TLS handshakes (no or foreign certificate, plaintext)
    std::uint64_t timed_out = 0;    // closed by a deadline
  };
  Stats stats() const;  // thread-safe

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace wandrec::net
