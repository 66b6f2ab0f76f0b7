#include "daemon/config.hpp"

#include <algorithm>

namespace wandrec::daemon {
namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::filesystem::path path_key(TomlReader& r, std::string_view key,
                               const std::filesystem::path& base, const std::string& fallback,
                               bool required) {
  auto v = r.get_string(key);
  if (!v) {
    if (required) r.fail("", "missing key \"" + std::string(key) + "\"");
    if (fallback.empty()) return {};
    v = fallback;
  }
  if (v->empty()) r.fail(key, "must not be empty");
  std::filesystem::path p(*v);
  return p.is_absolute() ? p : (base / p).lexically_normal();
}

std::chrono::milliseconds ms_key(TomlReader& r, std::string_view key, std::int64_t fallback,
                                 std::int64_t lo, std::int64_t hi) {
  const std::int64_t v = r.get(key, fallback);
  if (v < lo || v > hi) {
    r.fail(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "] (got " +
                    std::to_string(v) + ")");
  }
  return std::chrono::milliseconds(v);
}

std::string choice(TomlReader& r, std::string_view key, const std::string& fallback,
                   const std::vector<std::string>& known, const std::vector<std::string>& built) {
  const std::string v = r.get(key, fallback);
  if (std::find(known.begin(), known.end(), v) == known.end()) {
    r.fail(key, "unknown value \"" + v + "\" (known: " + join(known) + ")");
  }
  if (std::find(built.begin(), built.end(), v) == built.end()) {
    r.fail(key, "\"" + v + "\" is not built into this wandrecd (available: " + join(built) + ")");
  }
  return v;
}

std::string button_name(TomlReader& r, std::string_view key, const std::string& fallback) {
  const std::string v = r.get(key, fallback);
  if (v.empty()) r.fail(key, "must not be empty");
  for (char c : v) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) r.fail(key, "\"" + v + "\" may only hold a-z, 0-9, '_' and '-'");
  }
  return v;
}

void read_daemon(TomlReader& t, DaemonConfig& c, const std::filesystem::path& base) {
  c.spool_dir = path_key(t, "spool_dir", base, c.spool_dir.string(), false);
  c.control_socket = path_key(t, "control_socket", base, c.control_socket.string(), false);
  c.control_group = t.get("control_group", c.control_group);
  c.log_level = t.get("log_level", c.log_level);
  static const std::vector<std::string> levels{"trace", "debug", "info", "warn", "error"};
  if (std::find(levels.begin(), levels.end(), c.log_level) == levels.end()) {
    t.fail("log_level", "unknown level \"" + c.log_level + "\" (known: " + join(levels) + ")");
  }
  c.journal_sync = ms_key(t, "journal_sync_ms", 100, 1, 100);
  t.finish();
}

void read_camera(TomlReader& t, DaemonConfig& c, const std::filesystem::path& base) {
  c.camera_source = choice(t, "source", c.camera_source, {"replay", "v4l2", "libcamera"},
                           available_camera_sources());
  auto replay = t.table("replay");
  if (c.camera_source == "replay") {
    if (!replay) t.fail("", "camera.source = \"replay\" needs a [camera.replay] table");
  }
  if (replay) {
    c.replay_dir = path_key(*replay, "dir", base, "", true);
    const std::string pace = replay->get("pace", "realtime");
    if (pace == "realtime") {
      c.replay_pace = drivers::ReplayPace::Realtime;
    } else if (pace == "fast") {
      c.replay_pace = drivers::ReplayPace::Fast;
    } else {
      replay->fail("pace", "expected \"realtime\" or \"fast\", got \"" + pace + "\"");
    }
    replay->finish();
  }
  auto v4l2 = t.table("v4l2");
  if (c.camera_source == "v4l2" && !v4l2) {
    t.fail("", "camera.source = \"v4l2\" needs a [camera.v4l2] table");
  }
  if (v4l2) c.v4l2 = drivers::v4l2_options_from_toml(*v4l2);
  auto lc = t.table("libcamera");
  if (c.camera_source == "libcamera" && !lc) {
    t.fail("", "camera.source = \"libcamera\" needs a [camera.libcamera] table");
  }
  if (lc) c.libcamera = drivers::libcamera_options_from_toml(*lc);
  t.finish();
}

void read_tracker(TomlReader& t, DaemonConfig& c, const std::filesystem::path& base) {
  c.cube_file = path_key(t, "cube", base, "", true);
  c.camera_file = path_key(t, "camera", base, "", true);
  if (auto d = t.table("detector")) {
    c.detector = tracker::detector_settings_from_toml(*d);
    d->finish();
  }
  t.finish();
}

void read_buttons(TomlReader& t, DaemonConfig& c, const std::filesystem::path& base) {
  c.buttons_source = choice(t, "source", c.buttons_source, {"replay", "gpio", "serial"},
                            available_button_sources());
  c.buttons.record = button_name(t, "record", c.buttons.record);
  c.buttons.cancel = button_name(t, "cancel", c.buttons.cancel);
  c.buttons.mark = button_name(t, "mark", c.buttons.mark);
  if (c.buttons.record == c.buttons.cancel || c.buttons.record == c.buttons.mark ||
      c.buttons.cancel == c.buttons.mark) {
    t.fail("", "record, cancel and mark must be different buttons");
  }
  c.buttons.long_press_ns = ms_key(t, "long_press_ms", 800, 0, 10000).count() * 1'000'000;
  auto replay = t.table("replay");
  if (c.buttons_source == "replay" && !replay) {
    t.fail("", "buttons.source = \"replay\" needs a [buttons.replay] table");
  }
  if (replay) {
    c.events_file = path_key(*replay, "file", base, "", true);
    replay->finish();
  }
  auto gpio = t.table("gpio");
  if (c.buttons_source == "gpio" && !gpio) {
    t.fail("", "buttons.source = \"gpio\" needs a [buttons.gpio] table");
  }
  if (gpio) c.gpio_buttons = drivers::gpio_buttons_from_toml(*gpio);
  t.finish();
}

void read_emit(TomlReader& t, DaemonConfig& c) {
  if (auto f = t.get_string("formats")) {
    try {
      c.formats = emit::parse_formats(*f);
    } catch (const std::invalid_argument& e) {
      t.fail("formats", e.what());
    }
  }
  c.script_name = t.get("name", c.script_name);
  try {
    emit::validate_name(c.script_name);
  } catch (const std::invalid_argument& e) {
    t.fail("name", e.what());
  }
  c.relative = t.get("relative", c.relative);
  t.finish();
}

void read_server(TomlReader& t, DaemonConfig& c) {
  c.server.enabled = t.get("enabled", c.server.enabled);
  c.server.host = t.get("host", c.server.host);
  if (c.server.host.empty()) t.fail("host", "must not be empty");
  const std::int64_t port = t.get("port", static_cast<std::int64_t>(c.server.port));
  if (port < 1 || port > 65535) {
    t.fail("port", "must be in [1, 65535] (got " + std::to_string(port) + ")");
  }
  c.server.port = static_cast<std::uint16_t>(port);
  c.server.connect_timeout = ms_key(t, "connect_timeout_ms", 5000, 100, 600000);
  c.server.io_timeout = ms_key(t, "io_timeout_ms", 10000, 100, 600000);
  c.server.backoff_initial = ms_key(t, "backoff_initial_ms", 200, 10, 600000);
  c.server.backoff_max = ms_key(t, "backoff_max_ms", 30000, 10, 3600000);
  if (c.server.backoff_max < c.server.backoff_initial) {
    t.fail("backoff_max_ms", "must be >= backoff_initial_ms");
  }
  t.finish();
}

DaemonConfig read_root(const toml::table& root, const std::string& source,
                       const std::filesystem::path& base) {
  DaemonConfig c;
  c.file = source;
  TomlReader r(root, source);
  if (auto t = r.table("daemon")) read_daemon(*t, c, base);
  if (auto t = r.table("camera")) {
    read_camera(*t, c, base);
  } else {
    r.fail("", "missing table [camera]");
  }
  if (auto t = r.table("tracker")) {
    read_tracker(*t, c, base);
  } else {
    r.fail("", "missing table [tracker] (cube and camera files)");
  }
  if (auto t = r.table("buttons")) {
    read_buttons(*t, c, base);
  } else {
    r.fail("", "missing table [buttons]");
  }
  if (auto t = r.table("pipeline")) c.pipeline = pipeline::params_from_toml(*t);
  if (auto t = r.table("emit")) read_emit(*t, c);
  if (auto t = r.table("server")) read_server(*t, c);
  if (auto t = r.table("serial")) {
    c.serial = drivers::serial_options_from_toml(*t);
  } else if (c.buttons_source == "serial") {
    r.fail("", "buttons.source = \"serial\" needs a [serial] table");
  }
  if (auto t = r.table("led")) c.led = drivers::gpio_led_from_toml(*t);
  r.finish();
  return c;
}

}  // namespace

std::vector<std::string> available_camera_sources() {
  std::vector<std::string> v{"replay", "v4l2"};
#ifdef WANDREC_HAVE_LIBCAMERA
  v.push_back("libcamera");
#endif
  return v;
}

std::vector<std::string> available_button_sources() {
  std::vector<std::string> v{"replay"};
#ifdef WANDREC_HAVE_GPIOD
  v.push_back("gpio");
#endif
  v.push_back("serial");
  return v;
}

DaemonConfig load_config(const std::filesystem::path& path) {
  const toml::table root = parse_toml_file(path);
  const auto base = std::filesystem::absolute(path).parent_path();
  return read_root(root, path.string(), base);
}

DaemonConfig parse_config(std::string_view text, const std::string& source,
                          const std::filesystem::path& base_dir) {
  const toml::table root = parse_toml_text(text, source);
  return read_root(root, source, base_dir);
}

}  // namespace wandrec::daemon
