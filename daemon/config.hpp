// SPDX-License-Identifier: MIT
#pragma once
// The daemon's configuration (/etc/wandrec/wandrec.toml; every key is
// documented in docs/config.md). load_config() reads the whole file through
// TomlReader: an unknown key or a bad value is an InputError naming
// file:line:column and the full key, and nothing is started. Relative paths
// in the file are relative to the file's own directory. A plain value type.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/toml_reader.hpp"
#include "daemon/net/mqtt_publisher.hpp"
#include "daemon/net/tls.hpp"
#include "daemon/take_machine.hpp"
#include "drivers/backend.hpp"
#include "emit/emit.hpp"
#include "pipeline/io/params_io.hpp"
#include "tracker/detector_settings.hpp"

namespace wandrec::daemon {

struct ServerSettings {
  std::string host = "127.0.0.1";
  std::uint16_t port = 7450;
  std::chrono::milliseconds connect_timeout{5000};
  std::chrono::milliseconds io_timeout{10000};
  std::chrono::milliseconds backoff_initial{200};
  std::chrono::milliseconds backoff_max{30000};
  bool enabled = true;  // false: sessions stay local, nothing is uploaded
  // The name this wand gives itself on a plaintext link (insecure_plaintext);
  // over TLS its certificate's CN names it.
  std::string client;
  // Mutual TLS: CA, the wand's certificate and key (`wandrec pki enroll`).
  net::TlsSettings tls{"/etc/wandrec/pki/ca.crt", "/etc/wandrec/pki/wand.crt",
                       "/etc/wandrec/pki/wand.key", false};
};

// [mqtt]: the live pose stream (daemon/net/live_publisher.hpp).
struct LiveStreamSettings {
  net::MqttOptions broker;              // host, port, TLS files, username; password read at start
  std::filesystem::path password_file;  // empty: no password
  std::string client;                   // <client> of wandrec/live/<client>/pose
  double rate_hz = 60;
};

struct DaemonConfig {
  std::filesystem::path file;  // where it was read from

  // [daemon]
  std::filesystem::path spool_dir = "/var/lib/wandrec";
  std::filesystem::path control_socket = "/run/wandrec/control.sock";
  std::string control_group;  // "" = the daemon's own group
  std::string log_level = "info";
  std::chrono::milliseconds journal_sync{100};

  // [camera] source and the options of its table ([camera.<source>]; the
  // back ends and their option types are listed in drivers/registry.hpp)
  drivers::BackendChoice camera_source{"replay", {}};

  // [tracker]
  std::filesystem::path cube_file;
  std::filesystem::path camera_file;
  tracker::DetectorSettings detector;

  // [buttons] source and its options ([buttons.replay], [buttons.gpio],
  // [serial]), and the button names
  drivers::BackendChoice buttons_source{"replay", {}};
  ButtonMap buttons;
  // [led]: the status LED's back end and options (name empty: no LED), for
  // drivers::make_status_led().
  drivers::BackendChoice status_led;

  // [pipeline]
  pipeline::Params pipeline;

  // [emit]
  std::vector<emit::Format> formats{emit::Format::Mrs, emit::Format::Gltf};
  std::string script_name = "take";
  bool relative = true;
  emit::Playback playback;  // call_start, call_scale, call_repeat
  // frame: the axes the outputs state; absent = the camera file's (world
  // when it has [world_from_camera]), see emit_frame().
  std::optional<emit::Frame> frame;
  emit::GltfSampling gltf_sampling;  // gltf_sampling: "cubic" or "linear:HZ"
  bool gltf_mesh = true;             // gltf_mesh
  double bvh_rate_hz = 60.0;         // bvh_rate

  // [server]
  ServerSettings server;

  // [mqtt] (absent: no live stream)
  std::optional<LiveStreamSettings> mqtt;
};

DaemonConfig load_config(const std::filesystem::path& path);

// The frame of the emitted files: [emit] frame, or the camera's when the key
// is absent (the tracker gives world poses when the camera file has
// [world_from_camera]). Throws std::runtime_error naming the config file and
// emit.frame when the key contradicts the camera file.
emit::Frame emit_frame(const DaemonConfig& c, bool camera_has_world);
// From text; relative paths resolve against `base_dir`.
DaemonConfig parse_config(std::string_view text, const std::string& source,
                          const std::filesystem::path& base_dir);

}  // namespace wandrec::daemon
