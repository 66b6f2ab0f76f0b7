// SPDX-License-Identifier: MIT
#pragma once
// Uploader: sends the outbox's pending jobs to the server (docs/protocol.md)
// over mutual TLS 1.3 (the server's certificate must come from the CA of
// `tls.ca_file` and name `host`; ours is `tls.cert_file`) and removes each
// job only after the server's ACK for exactly that session id, name and
// SHA-256. A server that fails the check gets nothing: the job stays. A job
// whose content no longer matches the SHA-256 taken at enqueue is not sent
// but moved to failed/ (counted in UploaderStatus::corrupt, on_failed is
// called with a hash-mismatch reply). Connection failures, timeouts and retryable error
// replies keep the job and retry after an exponential backoff with jitter;
// permanent error replies (bad name, conflict, validation failure, ...) move
// the job to the outbox's failed/ directory so it is neither lost nor
// retried forever. An error reply that names another session id or file
// name answers no upload of ours: it is handled like a mismatching ACK.
//
// Threading: the Uploader owns an asio::io_context and runs it on its own
// thread between start() and stop(). The callbacks (progress, on_acked,
// on_failed) are called on that thread and must not call stop(). start(),
// stop(), notify() and status() may be called from any other thread. stop()
// is clean: it closes the connection, lets the upload coroutine finish and
// joins the thread; a job whose ack had not arrived stays pending. The
// Outbox must outlive the Uploader. start() may be called once.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "daemon/net/outbox.hpp"
#include "daemon/net/protocol.hpp"
#include "daemon/net/tls.hpp"

namespace wandrec::net {

// Reconnect delay after `attempt` consecutive failures (attempt 0 = first
// retry): ceiling = min(max, initial * factor^attempt); the delay is drawn
// uniformly from [ceiling * (1 - jitter), ceiling].
struct BackoffParams {
  std::chrono::milliseconds initial{200};
  double factor = 2.0;
  std::chrono::milliseconds max{30000};
  double jitter = 0.5;  // 0 = none, 1 = "full jitter" (anything in [0, ceiling])
};

// Pure: `unit` in [0, 1] selects the point in the jitter interval (0 gives
// the shortest, 1 the longest delay).
std::chrono::milliseconds backoff_ceiling(const BackoffParams& p, unsigned attempt);
std::chrono::milliseconds backoff_delay(const BackoffParams& p, unsigned attempt, double unit);

struct UploaderConfig {
  std::string host = "127.0.0.1";
  std::uint16_t port = 0;
  TlsSettings tls;  // CA, our certificate and key (TLS files are loaded per connection)
  // On a plaintext link, the name sent in a HELLO before the first upload,
  // which the receiver stores the files under (by the session id rule);
  // empty: no HELLO. Over TLS the certificate's CN names the client.
  std::string client;
  BackoffParams backoff;
  std::chrono::milliseconds connect_timeout{5000};
  // Longest wait for one chunk to be written or for the reply to a frame.
  std::chrono::milliseconds io_timeout{10000};
  // How often an idle uploader re-reads the outbox even without notify().
  std::chrono::milliseconds poll_interval{2000};
  std::size_t chunk_size = std::size_t{64} * 1024;
  std::uint64_t seed = 0;  // jitter random seed; 0 = from std::random_device
  // Bytes of the current frame written so far / frame size, after each chunk.
  std::function<void(const Job&, std::uint64_t sent, std::uint64_t total)> progress;
  std::function<void(const Job&, const Ack&)> on_acked;
  std::function<void(const Job&, const ErrorReply&)> on_failed;  // permanent rejection
};

struct UploaderStatus {
  bool running = false;
  bool connected = false;
  std::size_t pending = 0;    // jobs in the outbox at the last scan
  std::uint64_t acked = 0;    // jobs acked since start()
  std::uint64_t failed = 0;   // jobs moved to failed/ since start() (corrupt ones included)
  std::uint64_t corrupt = 0;  // jobs not sent: content differs from the hash taken at enqueue
  unsigned attempt = 0;       // consecutive failures (0 when healthy)
  std::string last_error;     // "" until something failed
};

class Uploader {
 public:
  Uploader(Outbox& outbox, UploaderConfig config);
  ~Uploader();  // stop()
  Uploader(const Uploader&) = delete;
  Uploader& operator=(const Uploader&) = delete;

  void start();
  // Wakes an idle uploader to look at the outbox now (after enqueue). Does
  // not cut a backoff wait short.
  void notify();
  void stop();
  UploaderStatus status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wandrec::net
