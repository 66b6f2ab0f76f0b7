// SPDX-License-Identifier: MIT
#include "daemon/config_check.hpp"

#include <filesystem>
#include <sstream>

#include "daemon/control_server.hpp"
#include "daemon/net/mqtt_publisher.hpp"
#include "daemon/net/tls.hpp"
#include "daemon/sources.hpp"
#include "daemon/spool_lock.hpp"
#include "drivers/registry.hpp"
#include "tracker/camera_model.hpp"
#include "tracker/cube_model.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::daemon {
namespace {

// None of the upload link's three TLS files is there: the wand is not
// enrolled yet. The uploader reads them at each connection attempt, so
// takes wait in the outbox until `wandrec pki enroll` puts them in place.
bool not_enrolled(const ServerSettings& s) {
  if (!s.enabled || s.tls.insecure_plaintext) return false;
  std::error_code ec;
  for (const auto* f : {&s.tls.ca_file, &s.tls.cert_file, &s.tls.key_file})
    if (std::filesystem::exists(*f, ec) || ec) return false;
  return true;
}

}  // namespace

// In the order the daemon's start-up meets them (daemon.cpp).
void check_inputs(const DaemonConfig& c) {
  (void)make_sources(c);
  const tracker::CameraModel camera = tracker::load_camera_model(c.camera_file);
  (void)tracker::CubeTracker(tracker::load_cube_model(c.cube_file), camera, c.detector);
  (void)emit_frame(c, camera.world_from_camera.has_value());
  check_spool(c.spool_dir);
  check_control_socket(c.control_socket, c.control_group);
  (void)drivers::make_status_led(c.status_led);
  if (c.server.enabled && !c.server.tls.insecure_plaintext && !not_enrolled(c.server))
    net::check_client_tls_files(c.server.tls, "server.");
  if (c.mqtt) {
    const std::string bad = net::check_mqtt_options(
        c.mqtt->broker, {"mqtt.ca_file", "mqtt.cert_file", "mqtt.key_file"});
    if (!bad.empty()) throw std::runtime_error(c.file.string() + ": " + bad);
    if (!c.mqtt->password_file.empty())
      (void)net::read_password_file(c.mqtt->password_file.string(),
                                    c.file.string() + ": mqtt.password_file");
  }
}

std::string summary(const DaemonConfig& c) {
  std::ostringstream os;
  os << "config " << c.file.string() << ": OK\n"
     << "  spool       " << c.spool_dir.string() << "\n"
     << "  control     " << c.control_socket.string()
     << (c.control_group.empty() ? "" : " (group " + c.control_group + ")") << "\n"
     << "  camera      " << c.camera_source.name << " " << drivers::describe_camera(c.camera_source)
     << "\n  tracker     cube " << c.cube_file.string() << ", camera " << c.camera_file.string()
     << "\n  buttons     " << c.buttons_source.name << " "
     << drivers::describe_buttons(c.buttons_source);
  os << " (record=" << c.buttons.record << " cancel=" << c.buttons.cancel
     << " mark=" << c.buttons.mark << ", long press " << c.buttons.long_press_ns / 1'000'000
     << " ms)\n  pipeline    R_D " << c.pipeline.rd_mm_s << " mm/s, R_K " << c.pipeline.rk_deg
     << " deg, " << c.pipeline.sections.size() << " sections\n  emit        ";
  for (std::size_t i = 0; i < c.formats.size(); ++i) {
    os << (i ? "," : "") << emit::to_string(c.formats[i]);
  }
  os << " as \"" << c.script_name << "\"\n  server      ";
  if (c.server.enabled) {
    os << c.server.host << ":" << c.server.port << "\n";
    if (not_enrolled(c.server))
      os << "  TLS         not enrolled yet: none of " << c.server.tls.ca_file.string() << ", "
         << c.server.tls.cert_file.string() << ", " << c.server.tls.key_file.string()
         << " is there; takes wait in the outbox until they are (wandrec pki enroll)\n";
  } else {
    os << "disabled (sessions stay local)\n";
  }
  if (c.mqtt) {
    os << "  live        wandrec/live/" << c.mqtt->client << "/pose on " << c.mqtt->broker.host
       << ":" << c.mqtt->broker.port << " ("
       << (c.mqtt->broker.ca_file.empty() ? "plain TCP" : "TLS") << "), up to " << c.mqtt->rate_hz
       << " Hz\n";
  }
  return os.str();
}

}  // namespace wandrec::daemon
