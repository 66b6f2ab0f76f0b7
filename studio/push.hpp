// SPDX-License-Identifier: MIT
#pragma once
// Sends a take's exported files to the MR server (the reference receiver
// `wandrec receive` speaks the same protocol) with the daemon's uploader
// (daemon/net): the files are queued in a private outbox in a temporary
// directory, sent, and each one counts as pushed only after the server's
// ack for its exact content. Blocks until every file is acked or rejected,
// or the timeout passes. Callable from any thread.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "daemon/net/tls.hpp"

namespace wandrec::studio {

struct PushResult {
  std::vector<std::string> acked;     // file names the server acked
  std::vector<std::string> rejected;  // "name: reason" for permanent rejections
  std::string error;                  // last connection error when not everything was acked
};

// Throws std::invalid_argument when the session id or a file name breaks
// the protocol's name rule, std::runtime_error on local I/O errors.
// `tls`: the wand's TLS files (as the daemon's [server] keys) or plaintext;
// `client`: on a plaintext link the name given in a HELLO, which the server
// files the takes under (over TLS the certificate's CN names the client).
PushResult push_files(const std::string& host, std::uint16_t port, const net::TlsSettings& tls,
                      const std::string& client, const std::string& session_id,
                      const std::vector<std::filesystem::path>& files,
                      std::chrono::milliseconds timeout);

}  // namespace wandrec::studio
