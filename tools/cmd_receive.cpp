// SPDX-License-Identifier: MIT
// `wandrec receive`: the reference receiver of the upload protocol
// (docs/protocol.md). Stores uploads atomically under DIR/<session>/<file>,
// rejects bad frames with an error reply, validates .mrs scripts with the
// reference parser (emit::parse_mrs) before acking. Stands in for the MR
// server in tests and demos. Logs every stored file and every rejection to
// stderr; prints "listening on HOST:PORT" on stdout once bound (port 0 picks
// a free port, so a test reads the line to learn it).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <asio.hpp>
#include <cstdint>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "daemon/net/protocol.hpp"
#include "daemon/net/receiver.hpp"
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

void run(const ReceiveOptions& o) {
  auto logger = spdlog::stderr_color_mt("receive");
  logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
  const auto [host, port] = split_listen(o.listen);

  asio::io_context io;
  net::ReceiverConfig cfg;
  cfg.host = host;
  cfg.port = port;
  cfg.dir = o.dir;
  cfg.max_payload = o.max_size;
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
    logger->info("{} {}/{} ({} bytes, sha256 {}) from {}",
                 e.duplicate ? "already stored" : "stored", e.session_id, e.name, e.size,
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
  rx->start();
  std::cout << "listening on " << rx->address() << ":" << rx->port() << std::endl;
  logger->info("listening on {}:{}, storing under {} (max {} bytes per file{})", rx->address(),
               rx->port(), o.dir, o.max_size, o.no_validate ? ", no .mrs validation" : "");
  io.run();  // returns once shutdown() closed the receiver and cancelled the signal wait
  logger->info("stopped after {} acked file(s)", acked);
}

const bool registered = register_command("receive", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "receive",
      "Reference receiver: store uploaded scripts under DIR/<session>/ (docs/protocol.md)");
  auto o = std::make_shared<ReceiveOptions>();
  sub->add_option("--listen", o->listen, "Address and port to listen on, HOST:PORT (port 0: any)")
      ->required();
  sub->add_option("--dir", o->dir, "Directory to store sessions in (created if missing)")
      ->required();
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
