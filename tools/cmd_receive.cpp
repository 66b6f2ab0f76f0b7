// SPDX-License-Identifier: MIT
// `wandrec receive`: the reference receiver of the upload protocol
// (docs/protocol.md). Mutual TLS 1.3 with the files of `wandrec pki init`
// (--pki DIR, or --ca/--cert/--key); stores uploads atomically under
// DIR/<client>/<session>/<file>, rejects bad frames with an error reply,
// validates .mrs scripts with the reference parser (emit::parse_mrs) before
// acking. Stands in for the MR server in tests and demos. Logs every stored
// file and every rejection to stderr; prints "listening on HOST:PORT" on
// stdout once bound (port 0 picks a free port, so a test reads the line to
// learn it). With --mqtt HOST:PORT every stored take is also published to
// that MQTT broker (daemon/net/take_publisher.hpp, docs/deploy.md).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <asio.hpp>
#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "daemon/net/mqtt_publisher.hpp"
#include "daemon/net/protocol.hpp"
#include "daemon/net/receiver.hpp"
#include "daemon/net/take_publisher.hpp"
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
  std::string mqtt;
  std::string mqtt_ca, mqtt_cert, mqtt_key;
  std::string mqtt_username, mqtt_password_file;
  std::string mqtt_client_id;
  double mqtt_settle = 2.0;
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

// The summary's facts of a take from its .mrs script: the method's name,
// the keyframe count and the time from the first keyframe to the last.
std::optional<net::TakeFacts> describe_mrs(const std::string& name, std::string_view content) {
  if (!name.ends_with(".mrs")) return std::nullopt;
  try {
    const emit::MrsScript script = emit::parse_mrs(content, name);
    net::TakeFacts f;
    f.name = script.method;
    f.keyframes = script.keyframes.size();
    if (!script.keyframes.empty())
      f.duration = script.keyframes.back().s.t - script.keyframes.front().s.t;
    return f;
  } catch (const InputError&) {
    return std::nullopt;  // stored with --no-validate: no facts
  }
}

// --mqtt HOST:PORT (a name or an address; IPv6 in brackets), port 1..65535.
net::MqttOptions mqtt_options(const ReceiveOptions& o) {
  net::MqttOptions m;
  const auto colon = o.mqtt.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == o.mqtt.size())
    throw CommandError("receive: --mqtt '" + o.mqtt + "' is not HOST:PORT", 2);
  m.host = o.mqtt.substr(0, colon);
  if (m.host.size() > 2 && m.host.front() == '[' && m.host.back() == ']')
    m.host = m.host.substr(1, m.host.size() - 2);
  const std::string port = o.mqtt.substr(colon + 1);
  unsigned long v = 0;
  for (char c : port) {
    if (c < '0' || c > '9' || v > 65535) {
      v = 0;
      break;
    }
    v = v * 10 + static_cast<unsigned long>(c - '0');
  }
  if (v == 0 || v > 65535)
    throw CommandError("receive: --mqtt '" + o.mqtt + "': port '" + port + "' is not 1..65535", 2);
  m.port = static_cast<std::uint16_t>(v);
  m.client_id = o.mqtt_client_id;
  m.ca_file = o.mqtt_ca;
  m.cert_file = o.mqtt_cert;
  m.key_file = o.mqtt_key;
  m.username = o.mqtt_username;
  m.reconnect_min = std::chrono::seconds(1);
  m.reconnect_max = std::chrono::seconds(5);
  m.publish_timeout = std::chrono::milliseconds(5000);
  const std::string bad = net::check_mqtt_options(m, {"--mqtt-ca", "--mqtt-cert", "--mqtt-key"});
  if (!bad.empty()) throw CommandError("receive: " + bad, 2);
  if (!o.mqtt_password_file.empty()) {
    if (o.mqtt_username.empty())
      throw CommandError("receive: --mqtt-password-file needs --mqtt-username", 2);
    try {
      m.password = net::read_password_file(o.mqtt_password_file, "--mqtt-password-file");
    } catch (const net::MqttError& e) {
      throw CommandError(std::string("receive: ") + e.what(), 2);
    }
  }
  return m;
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
  const bool mqtt_given = !o.mqtt.empty();
  if (!mqtt_given &&
      !(o.mqtt_ca.empty() && o.mqtt_cert.empty() && o.mqtt_key.empty() && o.mqtt_username.empty() &&
        o.mqtt_password_file.empty() && o.mqtt_client_id.empty()))
    throw CommandError("receive: the --mqtt-* options need --mqtt HOST:PORT", 2);
  if (!(o.mqtt_settle >= 0 && o.mqtt_settle <= 3600))
    throw CommandError(
        "receive: --mqtt-settle " + std::to_string(o.mqtt_settle) + " is not 0..3600 seconds", 2);
  std::unique_ptr<net::TakePublisher> fanout;
  if (mqtt_given) {
    net::TakePublisherConfig pc;
    pc.dir = o.dir;
    pc.mqtt = mqtt_options(o);
    pc.settle = std::chrono::milliseconds(static_cast<long>(o.mqtt_settle * 1000));
    pc.describe = describe_mrs;
    try {
      std::filesystem::create_directories(o.dir);
      fanout = std::make_unique<net::TakePublisher>(std::move(pc));
    } catch (const std::exception& e) {
      throw CommandError(std::string("receive: --mqtt: ") + e.what());
    }
    logger->info("publishing stored takes to MQTT broker {} ({}){}", o.mqtt,
                 o.mqtt_ca.empty() ? "plain TCP" : "TLS, CA " + o.mqtt_ca,
                 fanout->stats().pending
                     ? ", " + std::to_string(fanout->stats().pending) + " session(s) to check first"
                     : "");
  }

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
    if (fanout) fanout->stored(e.client, e.session_id, e.name);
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
  if (fanout) {
    const auto st = fanout->stats();
    logger->info("MQTT: {} message(s) published ({} take summaries), {} session(s) pending",
                 st.published, st.takes, st.pending);
  }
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
                  "Directory to store sessions in, one subdirectory per client: its "
                  "certificate's CN (plaintext: the name it states, else plaintext); created if "
                  "missing")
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
  sub->add_option("--mqtt", o->mqtt,
                  "Publish every stored take to this MQTT broker, HOST:PORT: each file retained "
                  "at QoS 1 on wandrec/takes/<client>/<session>/<file>, then a JSON summary on "
                  "wandrec/takes/<client>/<session> (docs/deploy.md)");
  sub->add_option("--mqtt-ca", o->mqtt_ca,
                  "TLS to the broker: the CA certificate (PEM) its certificate must come from");
  sub->add_option("--mqtt-cert", o->mqtt_cert,
                  "TLS client certificate (PEM) for a broker that requires one (with --mqtt-key)");
  sub->add_option("--mqtt-key", o->mqtt_key, "The private key (PEM) of --mqtt-cert");
  sub->add_option("--mqtt-username", o->mqtt_username, "Username to log in to the broker with");
  sub->add_option("--mqtt-password-file", o->mqtt_password_file,
                  "File whose first line is the broker password (with --mqtt-username)");
  sub->add_option("--mqtt-client-id", o->mqtt_client_id,
                  "MQTT client id (default: one the library makes up)");
  sub->add_option("--mqtt-settle", o->mqtt_settle,
                  "Seconds without a new file of a session before its summary is published")
      ->capture_default_str();
  sub->callback([o] { run(*o); });
});

}  // namespace
}  // namespace wandrec::tools
