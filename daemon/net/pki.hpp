// SPDX-License-Identifier: MIT
#pragma once
// A small private PKI for the upload link (docs/protocol.md, "Security"),
// made with OpenSSL: one CA, the receiver's certificate (extended key usage
// serverAuth, subject alternative names = the receiver's host names and
// addresses) and one certificate per wand (clientAuth, CN = the wand's
// name, which names its directory on the receiver). Keys are EC P-256.
//
// Layout of a PKI directory:
//   DIR/ca.key  DIR/ca.crt                 the CA (keep ca.key off the network)
//   DIR/receiver.key  DIR/receiver.crt     for `wandrec receive --pki DIR`
//   DIR/wands/NAME/{ca.crt,wand.crt,wand.key}  one wand's bundle, for its
//                                          /etc/wandrec/pki/
// Private keys are written 0600, certificates 0644 (both less if the umask
// says so). Nothing existing is overwritten.
#include <filesystem>
#include <string>
#include <vector>

namespace wandrec::net::pki {

struct InitOptions {
  // Host names and IP addresses the uploader may use to reach the receiver.
  std::vector<std::string> receiver_hosts{"localhost", "127.0.0.1", "::1"};
  std::string ca_name = "wandrec CA";
  int days = 3650;
};

// Makes DIR (if missing), the CA and the receiver's key and certificate.
// Throws std::runtime_error naming the file (e.g. when DIR/ca.key exists).
void init(const std::filesystem::path& dir, const InitOptions& options = {});

// Makes DIR/wands/NAME/ with a new key, a certificate for NAME signed by
// the CA of DIR, and a copy of ca.crt. NAME follows the protocol's name rule
// (1..64 of A-Z a-z 0-9 . _ -, not starting with '.'). Throws
// std::invalid_argument for a bad name, std::runtime_error otherwise.
// Returns the bundle's directory.
std::filesystem::path enroll(const std::filesystem::path& dir, const std::string& name,
                             int days = 3650);

}  // namespace wandrec::net::pki
