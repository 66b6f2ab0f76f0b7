// SPDX-License-Identifier: MIT
// `wandrec status|start|stop|sessions`: talk to a running wandrecd through
// its control socket (daemon/control_client.hpp, protocol in docs/daemon.md).
// Exit code 0 when the daemon answered ok, 1 when it refused, 2 when it
// could not be reached.
#include <iomanip>
#include <iostream>
#include <memory>

#include "daemon/control_client.hpp"
#include "tools/command.hpp"

namespace {

struct ControlOptions {
  std::string socket = wandrec::daemon::kDefaultControlSocket;
  bool json = false;
};

std::string str(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : std::string();
}

void print_status(const nlohmann::json& r) {
  std::cout << "state: " << str(r, "state") << "\n";
  if (!str(r, "session").empty()) {
    std::cout << "session: " << str(r, "session") << " (" << r.value("samples", 0) << " samples)\n";
  }
  std::cout << "processing queue: " << r.value("processing_queue", 0) << "\n"
            << "pending uploads: " << r.value("pending_uploads", 0) << "\n";
  if (r.contains("progress")) {
    const auto& p = r["progress"];
    if (!str(p, "processing").empty()) std::cout << "processing: " << str(p, "processing") << "\n";
    if (!str(p, "upload").empty()) std::cout << "last upload: " << str(p, "upload") << "\n";
  }
  if (r.contains("uploader")) {
    const auto& u = r["uploader"];
    std::cout << "server: " << (u.value("connected", false) ? "connected" : "not connected") << ", "
              << u.value("acked", 0) << " acked, " << u.value("failed", 0) << " rejected";
    if (!str(u, "last_error").empty()) std::cout << ", last error: " << str(u, "last_error");
    std::cout << "\n";
  }
  if (r.contains("live")) {
    const auto& l = r["live"];
    std::cout << "live stream: " << (l.value("connected", false) ? "connected" : "not connected")
              << ", " << l.value("sent", 0) << " sent, " << l.value("dropped", 0) << " dropped\n";
  }
  if (r.contains("camera")) {
    const auto& c = r["camera"];
    std::cout << "camera: " << str(c, "source") << ", " << c.value("frames", 0) << " frames, "
              << c.value("tracked", 0) << " tracked, " << c.value("late", 0) << " late, "
              << c.value("dropped", 0) << " dropped\n";
  }
  if (r.contains("buttons")) std::cout << "buttons: " << str(r["buttons"], "source") << "\n";
  if (!str(r, "error").empty()) std::cout << "error: " << str(r, "error") << "\n";
}

void print_sessions(const nlohmann::json& r) {
  if (!r.contains("sessions") || r["sessions"].empty()) {
    std::cout << "no sessions\n";
    return;
  }
  std::cout << std::left << std::setw(24) << "SESSION" << std::setw(14) << "STATUS" << std::setw(9)
            << "SAMPLES"
            << "KEYFRAMES\n";
  for (const auto& s : r["sessions"]) {
    std::cout << std::setw(24) << str(s, "id") << std::setw(14) << str(s, "status") << std::setw(9)
              << (s.contains("samples") ? s["samples"].dump() : "-")
              << (s.contains("keyframes") ? s["keyframes"].dump() : "-") << "\n";
  }
}

void run(const std::string& cmd, const ControlOptions& o) {
  nlohmann::json reply;
  try {
    reply = wandrec::daemon::control_request(o.socket, {{"cmd", cmd}});
  } catch (const std::exception& e) {
    throw wandrec::tools::CommandError(e.what(), 2);
  }
  if (o.json) {
    std::cout << reply.dump(2) << "\n";
  } else if (reply.value("ok", false)) {
    if (cmd == "status") {
      print_status(reply);
    } else if (cmd == "sessions") {
      print_sessions(reply);
    } else {
      std::cout << cmd << ": session " << str(reply, "session") << "\n";
    }
  }
  if (!reply.value("ok", false)) {
    throw wandrec::tools::CommandError(cmd + ": " + str(reply, "error"), 1);
  }
}

void add(CLI::App& app, const std::string& cmd, const std::string& help) {
  auto* sub = app.add_subcommand(cmd, help);
  auto o = std::make_shared<ControlOptions>();
  sub->add_option("--socket", o->socket, "wandrecd control socket")->capture_default_str();
  sub->add_flag("--json", o->json, "print the daemon's JSON reply");
  sub->callback([cmd, o] { run(cmd, *o); });
}

const bool registered = wandrec::tools::register_command("control", [](CLI::App& app) {
  add(app, "status", "Show the running wandrecd's state, queue and upload progress");
  add(app, "start", "Start a take on the running wandrecd (as the record button would)");
  add(app, "stop", "Stop the running wandrecd's take; it is then processed and uploaded");
  add(app, "sessions", "List the running wandrecd's sessions and their status");
});

}  // namespace
