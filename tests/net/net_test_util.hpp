// SPDX-License-Identifier: MIT
#pragma once
// Helpers of the wandrec_net tests: a scratch directory under the build
// tree, whole-file reads, a receiver running on its own io thread (over TLS
// with the test PKI, test_pki.hpp), and
// bounded waiting for a condition (polling; the bound only stops a hung test).
#include <asio.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "daemon/net/receiver.hpp"
#include "test_pki.hpp"

namespace wandrec::net::test {

inline std::filesystem::path make_temp_dir(const std::string& tag) {
  const auto base = std::filesystem::path(WANDREC_BINARY_DIR) / "test-tmp";
  std::filesystem::create_directories(base);
  std::string tmpl = (base / (tag + "-XXXXXX")).string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed for " + tmpl);
  return tmpl;
}

struct TempDir {
  explicit TempDir(const std::string& tag) : path(make_temp_dir(tag)) {}
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::filesystem::path path;
};

inline std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void write_file(const std::filesystem::path& p, const std::string& content) {
  std::ofstream out(p, std::ios::binary);
  out << content;
}

// Regular files below `dir`, recursively (temporary files included).
inline std::size_t count_files(const std::filesystem::path& dir) {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) ++n;
  return n;
}

// Deterministic binary content with every byte value.
inline std::string pattern(std::size_t n, unsigned seed) {
  std::string s(n, '\0');
  std::uint32_t x = 2463534242u ^ seed;
  for (auto& c : s) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    c = static_cast<char>(x & 0xff);
  }
  return s;
}

// Polls `pred` until true or `limit` elapsed; returns the last value.
inline bool wait_until(const std::function<bool()>& pred,
                       std::chrono::milliseconds limit = std::chrono::seconds(20)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!pred()) {
    if (std::chrono::steady_clock::now() > end) return pred();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// A port that was free a moment ago (bound, then released).
inline std::uint16_t free_port() {
  asio::io_context io;
  asio::ip::tcp::acceptor a(io, asio::ip::tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  return a.local_endpoint().port();
}

// A Receiver on its own io thread; without TLS settings it uses the test
// PKI's receiver certificate.
class ReceiverThread {
 public:
  explicit ReceiverThread(ReceiverConfig cfg) {
    if (cfg.tls.ca_file.empty() && !cfg.tls.insecure_plaintext) cfg.tls = test_pki().receiver();
    receiver_ = std::make_unique<Receiver>(io_, std::move(cfg));
    receiver_->start();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~ReceiverThread() { stop(); }
  void stop() {
    if (!thread_.joinable()) return;
    receiver_->stop();
    thread_.join();
  }
  std::uint16_t port() const { return receiver_->port(); }
  Receiver::Stats stats() const { return receiver_->stats(); }

 private:
  asio::io_context io_;
  std::unique_ptr<Receiver> receiver_;
  std::thread thread_;
};

}  // namespace wandrec::net::test
