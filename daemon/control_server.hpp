// SPDX-License-Identifier: MIT
#pragma once
// The daemon's control socket: a Unix stream socket (mode 0660, group
// [daemon] control_group) speaking one JSON object per line each way
// (docs/daemon.md): request {"cmd":"status"|"start"|"stop"|"sessions"},
// reply {"ok":true,...} or {"ok":false,"error":"..."}. One request per
// connection. A stale socket file left by a crash is replaced; a live one
// (another daemon answering) is an error.
//
// Threads: accepts and answers on the io_context it was given (the
// recorder's), so the handler runs on the recorder thread.
#include <asio/io_context.hpp>
#include <asio/local/stream_protocol.hpp>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

namespace wandrec::daemon {

class ControlServer {
 public:
  using Handler = std::function<nlohmann::json(const nlohmann::json& request)>;

  // Binds and listens; throws std::runtime_error naming the path.
  ControlServer(asio::io_context& io, std::filesystem::path path, const std::string& group,
                Handler handler);
  ~ControlServer();
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  void start();
  void stop();  // closes the socket and removes the file
  const std::filesystem::path& path() const { return path_; }

 private:
  void accept();

  asio::io_context& io_;
  std::filesystem::path path_;
  Handler handler_;
  asio::local::stream_protocol::acceptor acceptor_;
  bool stopped_ = false;
};

}  // namespace wandrec::daemon
