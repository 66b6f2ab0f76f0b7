// SPDX-License-Identifier: MIT
#pragma once
// The studio's HTTP server (cpp-httplib): the page and its vendored
// libraries as static files, and the JSON API of docs/studio.md over the
// pipeline (takes, samples, process, emit, push).
//
// Every path a request names goes through Takes (confined to the served
// directory). When ServerOptions::token is set, every /api request must
// carry it (header "Authorization: Bearer <token>" or query "token=");
// cmd_studio sets one whenever the server listens beyond loopback.
//
// Threading: run() serves on the calling thread with httplib's worker pool;
// handlers share only the read-only Takes and a mutex-guarded sample cache.
// stop() may be called from any thread and makes run() return.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "daemon/net/protocol.hpp"
#include "daemon/net/tls.hpp"
#include "studio/takes.hpp"

namespace wandrec::studio {

struct ServerOptions {
  std::string host = "127.0.0.1";
  int port = 8080;                // 0 = any free port (see Server::port())
  std::filesystem::path web_dir;  // index.html, the modules, vendor/
  std::string token;              // "" = none required
  std::string push_host;          // MR server (reference receiver) for /api/push; "" = none
  std::uint16_t push_port = 0;
  net::TlsSettings push_tls;  // the wand's TLS files for the push
  // The name a plaintext push gives in its HELLO (the daemon's [server] client).
  std::string push_client = net::host_client_name();
  std::chrono::milliseconds push_timeout{15000};
};

// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& host);
// 32 random hex digits from the system's random device.
std::string make_token();

class Server {
 public:
  Server(Takes takes, ServerOptions options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds the listening socket; throws std::runtime_error naming host:port.
  void bind();
  int port() const;  // the bound port, after bind()
  // Serves until stop(). Calls bind() first if needed.
  void run();
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wandrec::studio
