// SPDX-License-Identifier: MIT
// `wandrec studio`: serves the authoring studio (studio/server.hpp) for a
// take or a directory of takes until SIGINT/SIGTERM.
#include <signal.h>
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "common/heap_reuse.hpp"
#include "daemon/net/protocol.hpp"
#include "daemon/net/tls.hpp"
#include "studio/server.hpp"
#include "studio/takes.hpp"
#include "tools/command.hpp"

namespace wandrec::tools {
namespace {
namespace fs = std::filesystem;

struct StudioOptions {
  std::string path = ".";
  std::string listen = "127.0.0.1:8080";
  std::string web;
  std::string push;
  std::string push_pki = "/etc/wandrec/pki";
  bool push_insecure_plaintext = false;
  std::string push_client = net::host_client_name();
  std::string token;
};

std::pair<std::string, int> host_port(const std::string& text, const char* option) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw CommandError(std::string("studio: ") + option + " " + text + ": expected HOST:PORT", 2);
  std::string host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  int port = -1;
  try {
    std::size_t used = 0;
    port = std::stoi(text.substr(colon + 1), &used);
    if (used != text.size() - colon - 1) port = -1;
  } catch (const std::exception&) {
  }
  if (port < 0 || port > 65535)
    throw CommandError(std::string("studio: ") + option + " " + text + ": bad port", 2);
  return {host, port};
}

// The page: --web, else <exe>/../share/wandrec/studio (installed), else the build tree's.
fs::path web_dir(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    fs::path installed = exe.parent_path().parent_path() / "share/wandrec/studio";
    if (fs::is_regular_file(installed / "index.html", ec)) return installed;
  }
  return WANDREC_STUDIO_BUILD_WEB_DIR;
}

void run(const StudioOptions& o) {
  // Every change reruns the pipeline: its arrays are reused without page
  // faults, and the keyframe stage of a 5-minute take then runs in about
  // 0.6 of the time (docs/studio.md).
  reuse_freed_memory();
  studio::ServerOptions so;
  const auto [host, port] = host_port(o.listen, "--listen");
  so.host = host;
  so.port = port;
  so.web_dir = web_dir(o.web);
  if (!fs::is_regular_file(so.web_dir / "index.html"))
    throw CommandError("studio: " + so.web_dir.string() + " holds no index.html (see --web)");
  if (!o.push.empty()) {
    const auto [ph, pp] = host_port(o.push, "--push");
    so.push_host = ph;
    so.push_port = static_cast<std::uint16_t>(pp);
    const std::filesystem::path pki = o.push_pki;
    so.push_tls = o.push_insecure_plaintext
                      ? net::TlsSettings{{}, {}, {}, true}
                      : net::TlsSettings{pki / "ca.crt", pki / "wand.crt", pki / "wand.key", false};
    if (auto why = net::check_tls_settings(so.push_tls, ph))
      throw CommandError("studio: --push " + o.push + ": " + *why, 2);
    if (o.push_insecure_plaintext)
      std::cerr << "studio: INSECURE: pushes go to " << o.push << " in plaintext, without TLS\n";
    if (auto why = net::check_session_id(o.push_client))
      throw CommandError("studio: --push-client: " + *why, 2);
    so.push_client = o.push_client;
  }
  so.token = o.token;
  if (so.token.empty() && !studio::is_loopback(host)) so.token = studio::make_token();

  studio::Takes takes{fs::path(o.path)};
  const std::size_t count = takes.list().size();
  const std::string root = takes.root().string();
  studio::Server server(std::move(takes), so);
  server.bind();

  // SIGINT/SIGTERM end the server cleanly (a thread waits for them).
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread waiter([&] {
    int sig = 0;
    sigwait(&set, &sig);
    server.stop();
  });

  std::string url = "http://" + (host.find(':') != std::string::npos ? "[" + host + "]" : host) +
                    ":" + std::to_string(server.port()) + "/";
  if (!so.token.empty()) url += "?token=" + so.token;
  std::cout << "studio: " << count << (count == 1 ? " take" : " takes") << " in " << root << "\n";
  if (!so.token.empty()) std::cout << "studio: token " << so.token << "\n";
  std::cout << "studio: listening on " << url << std::endl;
  server.run();
  // Wakes the waiter's sigwait (SIGTERM is blocked in every thread), not a kill.
  pthread_kill(waiter.native_handle(), SIGTERM);  // NOLINT(bugprone-bad-signal-to-kill-thread)
  waiter.join();
}

const bool registered = register_command("studio", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "studio", "serve the authoring studio: see, tune, play, export and push takes in a browser");
  auto o = std::make_shared<StudioOptions>();
  sub->add_option("PATH", o->path,
                  "a pose CSV, a spool session directory, a spool or a receiver's directory "
                  "(default .)");
  sub->add_option("--listen", o->listen,
                  "HOST:PORT to serve on (default 127.0.0.1:8080; port 0 = any free port); "
                  "beyond loopback a token is required and printed");
  sub->add_option("--token", o->token, "require this token on every API request");
  sub->add_option("--push", o->push,
                  "HOST:PORT of the MR server (or `wandrec receive`) that Push sends to");
  sub->add_option("--push-pki", o->push_pki,
                  "directory of the wand's ca.crt, wand.crt and wand.key (from `wandrec pki "
                  "enroll`) for the push's mutual TLS")
      ->capture_default_str();
  sub->add_flag("--push-insecure-plaintext", o->push_insecure_plaintext,
                "push without TLS (loopback addresses only)");
  sub->add_option("--push-client", o->push_client,
                  "the name a plaintext push gives the server, which files the takes under it "
                  "(as wandrecd's [server] client; over TLS the certificate's name counts)")
      ->capture_default_str();
  sub->add_option("--web", o->web, "directory of the page (default: the installed one)");
  sub->callback([o] { run(*o); });
});

}  // namespace
}  // namespace wandrec::tools
