#pragma once
// The daemon's configuration (/etc/wandrec/wandrec.toml; every key is
// documented in docs/config.md). load_config() reads the whole file through
// TomlReader: an unknown key or a bad value is a ConfigError naming
// file:line:column and the full key, and nothing is started. Relative paths
// in the file are relative to the file's own directory. A plain value type.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/toml_reader.hpp"
#include "daemon/take_machine.hpp"
#include "drivers/gpio/gpio_options.hpp"
#include "drivers/libcamera/libcamera_options.hpp"
#include "drivers/replay/replay_clock.hpp"
#include "drivers/serial/wand_link_source.hpp"
#include "drivers/v4l2/v4l2_options.hpp"
#include "emit/emit.hpp"
#include "pipeline/params.hpp"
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
};

struct DaemonConfig {
  std::filesystem::path file;  // where it was read from

  // [daemon]
  std::filesystem::path spool_dir = "/var/lib/wandrec";
  std::filesystem::path control_socket = "/run/wandrec/control.sock";
  std::string control_group;  // "" = the daemon's own group
  std::string log_level = "info";
  std::chrono::milliseconds journal_sync{100};

  // [camera]
  std::string camera_source = "replay";
  std::filesystem::path replay_dir;  // [camera.replay] dir
  drivers::ReplayPace replay_pace = drivers::ReplayPace::Realtime;
  drivers::V4l2Options v4l2;            // [camera.v4l2]
  drivers::LibcameraOptions libcamera;  // [camera.libcamera]

  // [tracker]
  std::filesystem::path cube_file;
  std::filesystem::path camera_file;
  tracker::DetectorSettings detector;

  // [buttons]
  std::string buttons_source = "replay";
  ButtonMap buttons;
  std::filesystem::path events_file;                     // [buttons.replay] file
  std::vector<drivers::GpioButtonOptions> gpio_buttons;  // [buttons.gpio]
  drivers::SerialOptions serial;                         // [serial]
  std::optional<drivers::GpioLedOptions> led;            // [led]: status LED

  // [pipeline]
  pipeline::Params pipeline;

  // [emit]
  std::vector<emit::Format> formats{emit::Format::Mrs, emit::Format::Gltf};
  std::string script_name = "take";
  bool relative = true;

  // [server]
  ServerSettings server;
};

// The camera and button back ends this build of wandrecd can use.
std::vector<std::string> available_camera_sources();
std::vector<std::string> available_button_sources();

DaemonConfig load_config(const std::filesystem::path& path);
// From text; relative paths resolve against `base_dir`.
DaemonConfig parse_config(std::string_view text, const std::string& source,
                          const std::filesystem::path& base_dir);

}  // namespace wandrec::daemon
