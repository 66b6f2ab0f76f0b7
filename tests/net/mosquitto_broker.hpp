// SPDX-License-Identifier: MIT
#pragma once
// A real MQTT broker for tests: Debian's mosquitto (/usr/sbin/mosquitto)
// started on a free loopback port with its own configuration and
// persistence file in a scratch directory (retained messages survive a
// restart), as the current user, stopped with SIGTERM. restart() keeps the port.
// `listener_options` go right after the listener line (TLS files, an
// acl_file, ...).
#include <pwd.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <asio.hpp>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

extern char** environ;

namespace wandrec::net::test {

inline constexpr const char* kMosquitto = "/usr/sbin/mosquitto";

class MosquittoBroker {
 public:
  explicit MosquittoBroker(std::filesystem::path dir, const std::string& listener_options = "")
      : dir_(std::move(dir)) {
    {
      asio::io_context io;
      asio::ip::tcp::acceptor probe(io, {asio::ip::make_address("127.0.0.1"), 0});
      port_ = probe.local_endpoint().port();
    }
    {
      std::ofstream conf(dir_ / "mosquitto.conf");
      // as root mosquitto would switch to its own user, which cannot write
      // the scratch directory; naming the current user keeps it
      const passwd* me = ::getpwuid(::geteuid());
      conf << "listener " << port_ << " 127.0.0.1\n"
           << listener_options << "user " << (me ? me->pw_name : "root") << "\n"
           << "allow_anonymous true\n"
           << "persistence true\n"
           << "persistence_location " << dir_.string() << "/\n"
           << "log_dest file " << (dir_ / "mosquitto.log").string() << "\n";
    }  // closed (flushed) before mosquitto reads it
    start();
  }
  ~MosquittoBroker() { stop(); }
  MosquittoBroker(const MosquittoBroker&) = delete;
  MosquittoBroker& operator=(const MosquittoBroker&) = delete;

  std::uint16_t port() const { return port_; }

  void start() {
    if (pid_ > 0) return;
    const std::string conf = (dir_ / "mosquitto.conf").string();
    char* argv[] = {const_cast<char*>(kMosquitto), const_cast<char*>("-c"),
                    const_cast<char*>(conf.c_str()), nullptr};
    if (::posix_spawn(&pid_, kMosquitto, nullptr, nullptr, argv, environ) != 0) {
      pid_ = -1;
      throw std::runtime_error(std::string("cannot start ") + kMosquitto +
                               " (apt-get install mosquitto)");
    }
    // ready once it accepts connections (bounded: a broker that never
    // listens fails the test instead of hanging it)
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < until) {
      asio::io_context io;
      asio::ip::tcp::socket s(io);
      asio::error_code ec;
      s.connect({asio::ip::make_address("127.0.0.1"), port_}, ec);
      if (!ec) return;
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("mosquitto exited at start (see " +
                                 (dir_ / "mosquitto.log").string() + ")");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    stop();
    throw std::runtime_error("mosquitto does not listen on 127.0.0.1:" + std::to_string(port_));
  }

  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

  void restart() {
    stop();
    start();
  }

 private:
  std::filesystem::path dir_;
  std::uint16_t port_ = 0;
  pid_t pid_ = -1;
};

}  // namespace wandrec::net::test
