// SPDX-License-Identifier: MIT
// `wandrec receive`: the reference receiver of the upload protocol
// (docs/protocol.md). Mutual TLS 1.3 with the files of `wandrec pki init`
// (--pki DIR, or --ca/--cert/--key); stores uploads atomically under
// DIR/<client>/<session>/<file>, rejects bad frames with an error reply,
// validates .mrs scripts with the reference parser (emit::parse_mrs) before
// acking. Stands in for the MR server in tests and demos. Logs every stored
// file and every rejection to stderr; prints "listening on HOST:PORT" on
// stdout once bound (port 0 picks a free port, so a test reads the line to
// learn it).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <asio.hpp>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "daemon/net/protocol.hpp"
#include "daemon/net/receiver.hpp"
#include "daemon/net/tls.hpp"
#include "emit/mrscript.hpp"
#include "tools/command.hpp"

namespace wandrec::tools {
namespace {

struct ReceiveOptions {
  std::string listen;
  std::string dir;
  std::uint64_t max_size = net::kDefaultMaxPayload;
  std::uint64_t once = 0;
  bool no_validate = false;
  std::string pki;
  std::string ca, cert, key;
  bool insecure_plaintext = false;
  std::size_t max_connections = 64;
};

// "HOST:PORT" or "[V6ADDR]:PORT".
std::pair<std::string, std::uint16_t> split_listen(const std::string& s) {
  const auto colon = s.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == s.size())
    throw CommandError("receive: --listen '" + s + "' is not HOST:PORT", 2);
  std::string host = s.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  const std::string port = s.substr(colon + 1);
  unsigned long v = 0;
  for (char c : port) {
    if (c < '0' || c > '9' || v > 65535)
      throw CommandError("receive: --listen '" + s + "': port '" + port + "' is not 0..65535", 2);
    v = v * 10 + static_cast<unsigned long>(c - '0');
  }
  if (v > 65535)
    throw CommandError("receive: --listen '" + s + "': port '" + port + "' is not 0..65535", 2);
  asio::error_code ec;
  asio::ip::make_address(host, ec);
  if (ec)
    throw CommandError("receive: --listen '" + s + "': '" + host +
                           "' is not an IP address (use e.g. 127.0.0.1 or [::1])",
                       2);
  return {host, static_cast<std::uint16_t>(v)};
}

// .mrs files must parse with the reference parser; other files pass.
std::optional<std::string> validate_mrs(const std::string& name, std::string_view content) {
  if (!name.ends_with(".mrs")) return std::nullopt;
  try {
    emit::parse_mrs(content, name);
  } catch (const InputError& e) {
    return std::string(e.what());
  }
  return std::nullopt;
}

net::TlsSettings tls_settings(const ReceiveOptions& o, const std::string& host) {
  net::TlsSettings t;
  if (!o.pki.empty()) {
    t.ca_file = std::filesystem::path(o.pki) / "ca.crt";
    t.cert_file = std::filesystem::path(o.pki) / "receiver.crt";
    t.key_file = std::filesystem::path(o.pki) / "receiver.key";
  }
  if (!o.ca.empty()) t.ca_file = o.ca;
  if (!o.cert.empty()) t.cert_file = o.cert;
  if (!o.key.empty()) t.key_file = o.key;
  t.insecure_plaintext = o.insecure_plaintext;
  if (o.insecure_plaintext && !(o.pki.empty() && o.ca.empty() && o.cert.empty() && o.key.empty()))
    throw CommandError("receive: --insecure-plaintext and TLS files exclude each other", 2);
  if (auto why = net::check_tls_settings(t, host))
    throw CommandError("receive: " + *why +
                           " (give --pki DIR from `wandrec pki init`, or --ca, --cert and --key; "
                           "--insecure-plaintext only on loopback)",
                       2);
  return t;
}

void run(const ReceiveOptions& o) {
  auto logger = spdlog::stderr_color_mt("receive");
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  spdlog::set_default_logger(logger);  // the receiver library logs here too
  const auto [host, port] = split_listen(o.listen);
  const net::TlsSettings tls = tls_settings(o, host);

  asio::io_context io;
  net::ReceiverConfig cfg;
  cfg.host = host;
  cfg.port = port;
  cfg.dir = o.dir;
  cfg.max_payload = o.max_size;
  cfg.tls = tls;
  cfg.max_connections = o.max_connections;
  if (!o.no_validate) cfg.validator = validate_mrs;
  std::uint64_t acked = 0;
  std::unique_ptr<net::Receiver> rx;
  asio::signal_set signals(io, SIGINT, SIGTERM);
  auto shutdown = [&] {
    rx->stop();
    asio::error_code ignored;
    signals.cancel(ignored);
  };
  cfg.on_acked = [&](const net::StoredEvent& e) {
    logger->info("{} {}/{}/{} ({} bytes, sha256 {}) from {}",
                 e.duplicate ? "already stored" : "stored", e.client, e.session_id, e.name, e.size,
                 net::to_hex(e.sha256), e.peer);
    ++acked;
    if (o.once > 0 && acked >= o.once) {
      logger->info("{} file(s) acked, exiting (--once)", acked);
      shutdown();
    }
  };
  cfg.on_rejected = [&](const net::RejectedEvent& e) {
    const std::string what =
        e.reply.session_id.empty() ? std::string("frame") : e.reply.session_id + "/" + e.reply.name;
    logger->warn(
        "rejected {} from {}: {} (offset {}): {}", what, e.peer, net::to_string(e.reply.code),
        e.reply.offset == net::kNoOffset ? std::string("-") : std::to_string(e.reply.offset),
        e.reply.message);
  };
  try {
    rx = std::make_unique<net::Receiver>(io, cfg);
  } catch (const std::system_error& e) {
    throw CommandError("receive: cannot listen on " + o.listen + ": " + e.what());
  } catch (const std::runtime_error& e) {
    throw CommandError(std::string("receive: ") + e.what());
  }
  signals.async_wait([&](const asio::error_code& ec, int sig) {
    if (ec) return;
    logger->info("signal {}: stopping", sig);
    shutdown();
  });
  if (tls.insecure_plaintext)
    logger->warn(
        "INSECURE: --insecure-plaintext: no TLS, any local process can upload (loopback only)");
  rx->start();
  std::cout << "listening on " << rx->address() << ":" << rx->port() << std::endl;
  logger->info("listening on {}:{} ({}), storing under {}/<client>/ (max {} bytes per file{})",
               rx->address(), rx->port(),
               tls.insecure_plaintext ? "plaintext" : "mutual TLS 1.3, CA " + tls.ca_file.string(),
               o.dir, o.max_size, o.no_validate ? ", no .mrs validation" : "");
  io.run();  // returns once shutdown() closed the receiver and cancelled the signal wait
  logger->info("stopped after {} acked file(s)", acked);
}

const bool registered = register_command("receive", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "receive",
      "Reference receiver: store uploaded scripts under DIR/<client>/<session>/ over mutual TLS "
      "(docs/protocol.md)");
  auto o = std::make_shared<ReceiveOptions>();
  sub->add_option("--listen", o->listen, "Address and port to listen on, HOST:PORT (port 0: any)")
      ->required();
  sub->add_option("--dir", o->dir,
                  "Directory to store sessions in, one subdirectory per client certificate's CN "
                  "(created if missing)")
      ->required();
  sub->add_option("--pki", o->pki,
                  "PKI directory of `wandrec pki init`: uses its ca.crt, receiver.crt and "
                  "receiver.key");
  sub->add_option("--ca", o->ca, "CA certificate (PEM) that client certificates must come from");
  sub->add_option("--cert", o->cert, "The receiver's certificate (PEM)");
  sub->add_option("--key", o->key, "The receiver's private key (PEM)");
  sub->add_flag("--insecure-plaintext", o->insecure_plaintext,
                "No TLS: anyone who reaches the port can upload (loopback addresses only)");
  sub->add_option("--max-connections", o->max_connections,
                  "Connections served at once; more are closed at once")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--max-size", o->max_size, "Largest accepted file in bytes")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  sub->add_option("--once", o->once, "Exit after N files were acked (0: run until SIGINT/SIGTERM)")
      ->capture_default_str();
  sub->add_flag("--no-validate", o->no_validate,
                "Accept .mrs files without checking them with the reference parser");
  sub->callback([o] { run(*o); });
});

}  // namespace
}  // namespace wandrec::tools
