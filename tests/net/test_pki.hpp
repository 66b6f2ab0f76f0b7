// SPDX-License-Identifier: MIT
#pragma once
// A throwaway PKI for the wandrec_net tests, made once per test process
// with net::pki (the product's own code) under the build tree and removed
// at exit: the CA, the receiver (localhost, 127.0.0.1, ::1) and the wands
// "wand-a" and "wand-b"; and a foreign PKI (another CA with its own
// receiver and wand "wand-a") for the lying-server and foreign-client tests.
#include <cstdlib>
#include <filesystem>
#include <string>

#include "daemon/net/pki.hpp"
#include "daemon/net/tls.hpp"

namespace wandrec::net::test {

class TestPki {
 public:
  explicit TestPki(const std::string& tag) {
    const auto base = std::filesystem::path(WANDREC_BINARY_DIR) / "test-tmp";
    std::filesystem::create_directories(base);
    std::string tmpl = (base / (tag + "-XXXXXX")).string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed for " + tmpl);
    root_ = tmpl;
    dir = root_ / "pki";
    pki::init(dir);
    pki::enroll(dir, "wand-a");
    pki::enroll(dir, "wand-b");
  }
  ~TestPki() {
    std::error_code ec;
    std::filesystem::remove_all(root_, ec);
  }
  TestPki(const TestPki&) = delete;
  TestPki& operator=(const TestPki&) = delete;

  TlsSettings receiver() const {
    return {dir / "ca.crt", dir / "receiver.crt", dir / "receiver.key", false};
  }
  TlsSettings wand(const std::string& name) const {
    const auto w = dir / "wands" / name;
    return {w / "ca.crt", w / "wand.crt", w / "wand.key", false};
  }

  std::filesystem::path dir;

 private:
  std::filesystem::path root_;
};

inline const TestPki& test_pki() {
  static const TestPki pki("pki");
  return pki;
}

inline const TestPki& foreign_pki() {
  static const TestPki pki("foreign-pki");
  return pki;
}

}  // namespace wandrec::net::test
