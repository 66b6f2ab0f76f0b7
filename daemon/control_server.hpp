// SPDX-License-Identifier: MIT
#pragma once
// The daemon's control socket: a Unix stream socket (mode 0660, group
// [daemon] control_group) speaking one JSON object per line each way
// (docs/daemon.md): request {"cmd":"status"|"start"|"stop"|"sessions"},
// reply {"ok":true,...} or {"ok":false,"error":"..."}. One request per
// connection. A stale socket file left by a crash is replaced; a live one
// (another daemon answering) is an error.
//
// Untrusted input: any bytes a client sends end in a reply (bad JSON,
// invalid UTF-8, a request over 4096 bytes, a throwing handler: an error
// reply that does not echo the request), never in an exception out of the
// io_context. A connection is closed when no byte arrives for `idle` or the
// request is not complete after `deadline`; at most `max_connections` are
// open at once (more are answered "busy" and closed); when accept fails
// (out of file descriptors) accepting pauses, from 50 ms doubling to 1 s.
//
// Threads: accepts and answers on the io_context it was given (the
// recorder's), so the handler runs on the recorder thread.
#include <asio/io_context.hpp>
#include <asio/local/stream_protocol.hpp>
#include <asio/steady_timer.hpp>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace wandrec::daemon {

struct ControlLimits {
  std::chrono::milliseconds idle{2000};      // longest pause between bytes of a request
  std::chrono::milliseconds deadline{5000};  // longest a connection stays open
  std::size_t max_connections = 32;
};

// Counters for `status` and the tests.
struct ControlStats {
  std::size_t accepted = 0;
  std::size_t refused_busy = 0;  // over max_connections
  std::size_t timed_out = 0;     // idle or deadline
  std::size_t bad_requests = 0;  // error replies to unusable requests
  std::size_t accept_errors = 0;
  std::size_t open = 0;
};

// What binding at `path` with `group` needs, checked without touching
// anything (ControlServer and `--check-config` both run it): the path fits
// a Unix socket address (< 108 bytes), is absent or a stale socket (not a
// live one, not another kind of file), its directory exists or can be
// created, and the group exists. Throws std::runtime_error naming the key.
void check_control_socket(const std::filesystem::path& path, const std::string& group);

class ControlServer {
 public:
  using Handler = std::function<nlohmann::json(const nlohmann::json& request)>;

  // Binds and listens; throws std::runtime_error naming the path.
  ControlServer(asio::io_context& io, std::filesystem::path path, const std::string& group,
                Handler handler, ControlLimits limits = {});
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  void start();
  void stop();  // closes the socket and removes the file
  const std::filesystem::path& path() const { return path_; }
  const ControlStats& stats() const { return *stats_; }

  // The reply to one request line (without its newline): the handler's
  // answer, or {"ok":false,"error":...} for bad JSON or a throwing handler.
  // Never throws; the result is valid UTF-8 JSON on one line.
  static std::string answer(const Handler& handler, const std::string& line, ControlStats& stats);

 private:
  void accept();

  std::filesystem::path path_;
  Handler handler_;
  ControlLimits limits_;
  asio::local::stream_protocol::acceptor acceptor_;
  asio::steady_timer backoff_;
  std::chrono::milliseconds backoff_delay_{0};
  std::shared_ptr<ControlStats> stats_ = std::make_shared<ControlStats>();
  std::shared_ptr<bool> stopped_ = std::make_shared<bool>(false);
};

}  // namespace wandrec::daemon
