// SPDX-License-Identifier: MIT
#include "daemon/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/number_format.hpp"
#include "daemon/net/protocol.hpp"
#include "drivers/registry.hpp"

namespace wandrec::daemon {
namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// An optional path key; `fallback` when absent.
std::filesystem::path path_key(TomlReader& r, std::string_view key,
                               const drivers::OptionContext& ctx,
                               const std::filesystem::path& fallback) {
  return r.has(key) ? ctx.path(r, key) : fallback;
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
  std::string v = r.get(key, fallback);
  if (std::find(known.begin(), known.end(), v) == known.end()) {
    r.fail(key, "unknown value \"" + v + "\" (known: " + join(known) + ")");
  }
  if (std::find(built.begin(), built.end(), v) == built.end()) {
    r.fail(key, "\"" + v + "\" is not built into this wandrecd (available: " + join(built) + ")");
  }
  return v;
}

std::string button_name(TomlReader& r, std::string_view key, const std::string& fallback) {
  std::string v = r.get(key, fallback);
  if (v.empty()) r.fail(key, "must not be empty");
  for (char c : v) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) r.fail(key, "\"" + v + "\" may only hold a-z, 0-9, '_' and '-'");
  }
  return v;
}

void read_daemon(TomlReader& t, DaemonConfig& c, const drivers::OptionContext& ctx) {
  c.spool_dir = path_key(t, "spool_dir", ctx, c.spool_dir);
  c.control_socket = path_key(t, "control_socket", ctx, c.control_socket);
  c.control_group = t.get("control_group", c.control_group);
  c.log_level = t.get("log_level", c.log_level);
  static const std::vector<std::string> levels{"trace", "debug", "info", "warn", "error"};
  if (std::find(levels.begin(), levels.end(), c.log_level) == levels.end()) {
    t.fail("log_level", "unknown level \"" + c.log_level + "\" (known: " + join(levels) + ")");
  }
  c.journal_sync = ms_key(t, "journal_sync_ms", 100, 1, 100);
  t.finish();
}

// The options table of a back end: under the kind's own table when its path
// starts with the kind ("camera.v4l2"), else from the root ("serial").
std::optional<TomlReader> backend_table(TomlReader& root, TomlReader& kind,
                                        const std::string& kind_name, const std::string& table) {
  const std::string prefix = kind_name + ".";
  if (table.starts_with(prefix)) return kind.table(table.substr(prefix.size()));
  return root.table(table);
}

// `source` of a [camera]/[buttons] table and the options of the chosen back
// end. Every back end's table present is read (so a typo is found before the
// source is switched to it); the chosen one's is required.
template <class Product>
drivers::BackendChoice read_source(TomlReader& root, TomlReader& kind, const std::string& kind_name,
                                   const std::vector<drivers::Backend<Product>>& backends,
                                   const std::string& fallback, const drivers::OptionContext& ctx) {
  drivers::BackendChoice chosen;
  chosen.name = choice(kind, "source", fallback, drivers::backend_names(backends, false),
                       drivers::backend_names(backends, true));
  for (const auto& b : backends) {
    auto table = backend_table(root, kind, kind_name, b.table);
    if (table) {
      std::any options = b.read_options(*table, ctx);
      if (b.name == chosen.name) chosen.options = std::move(options);
    } else if (b.name == chosen.name) {
      kind.fail("", kind_name + ".source = \"" + b.name + "\" needs a [" + b.table + "] table");
    }
  }
  return chosen;
}

// The status LED: the first back end whose table is present.
drivers::BackendChoice read_status_led(TomlReader& root, const drivers::OptionContext& ctx) {
  for (const auto& b : drivers::registry().status_leds) {
    auto table = root.table(b.table);
    if (!table) continue;
    drivers::BackendChoice chosen{b.name, b.read_options(*table, ctx)};
    if (!b.built_in()) {
      table->fail("", "a status LED needs the \"" + b.name +
                          "\" back end, which is not built into this wandrecd");
    }
    return chosen;
  }
  return {};
}

void read_camera(TomlReader& root, TomlReader& t, DaemonConfig& c,
                 const drivers::OptionContext& ctx) {
  c.camera_source =
      read_source(root, t, "camera", drivers::registry().cameras, c.camera_source.name, ctx);
  t.finish();
}

void read_tracker(TomlReader& t, DaemonConfig& c, const drivers::OptionContext& ctx) {
  c.cube_file = ctx.path(t, "cube");
  c.camera_file = ctx.path(t, "camera");
  if (auto d = t.table("detector")) {
    c.detector = tracker::detector_settings_from_toml(*d);
    d->finish();
  }
  t.finish();
}

void read_buttons(TomlReader& root, TomlReader& t, DaemonConfig& c,
                  const drivers::OptionContext& ctx) {
  c.buttons_source =
      read_source(root, t, "buttons", drivers::registry().buttons, c.buttons_source.name, ctx);
  c.buttons.record = button_name(t, "record", c.buttons.record);
  c.buttons.cancel = button_name(t, "cancel", c.buttons.cancel);
  c.buttons.mark = button_name(t, "mark", c.buttons.mark);
  if (c.buttons.record == c.buttons.cancel || c.buttons.record == c.buttons.mark ||
      c.buttons.cancel == c.buttons.mark) {
    t.fail("", "record, cancel and mark must be different buttons");
  }
  c.buttons.long_press_ns = ms_key(t, "long_press_ms", 800, 0, 10000).count() * 1'000'000;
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
  c.playback.start = t.get("call_start", c.playback.start);
  if (!std::isfinite(c.playback.start)) t.fail("call_start", "must be a finite number of seconds");
  c.playback.time_scale = t.get("call_scale", c.playback.time_scale);
  if (!std::isfinite(c.playback.time_scale) || !(c.playback.time_scale > 0.0)) {
    t.fail("call_scale",
           "must be finite and > 0 (got " + describe_double(c.playback.time_scale) + ")");
  }
  const std::string repeat = t.get("call_repeat", c.playback.loop ? "loop" : "once");
  if (repeat != "once" && repeat != "loop") {
    t.fail("call_repeat", "must be \"once\" or \"loop\" (got \"" + repeat + "\")");
  }
  c.playback.loop = repeat == "loop";
  if (auto f = t.get_string("frame")) {
    try {
      c.frame = emit::parse_frame(*f);
    } catch (const std::invalid_argument& e) {
      t.fail("frame", e.what());
    }
  }
  if (auto s = t.get_string("gltf_sampling")) {
    try {
      c.gltf_sampling = emit::parse_gltf_sampling(*s);
    } catch (const std::invalid_argument& e) {
      t.fail("gltf_sampling", e.what());
    }
  }
  c.gltf_mesh = t.get("gltf_mesh", c.gltf_mesh);
  c.bvh_rate_hz = t.get("bvh_rate", c.bvh_rate_hz);
  if (!std::isfinite(c.bvh_rate_hz) || c.bvh_rate_hz < 1.0 || c.bvh_rate_hz > 10000.0)
    t.fail("bvh_rate", "must be in 1..10000 Hz (got " + describe_double(c.bvh_rate_hz) + ")");
  t.finish();
}

void read_server(TomlReader& t, DaemonConfig& c, const drivers::OptionContext& ctx) {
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
  c.server.tls.ca_file = path_key(t, "ca_file", ctx, c.server.tls.ca_file);
  c.server.tls.cert_file = path_key(t, "cert_file", ctx, c.server.tls.cert_file);
  c.server.tls.key_file = path_key(t, "key_file", ctx, c.server.tls.key_file);
  c.server.tls.insecure_plaintext = t.get("insecure_plaintext", false);
  c.server.client = t.get("client", c.server.client);
  if (auto why = net::check_session_id(c.server.client)) t.fail("client", *why);
  if (c.server.tls.insecure_plaintext && !net::is_loopback_host(c.server.host))
    t.fail("insecure_plaintext",
           "is allowed only for a loopback host, not \"" + c.server.host + "\"");
  t.finish();
}

void read_mqtt(TomlReader& t, DaemonConfig& c, const drivers::OptionContext& ctx) {
  LiveStreamSettings m;
  m.broker.host = t.get("host", std::string());
  if (m.broker.host.empty()) t.fail("host", "is required: the MQTT broker, name or address");
  const std::int64_t port = t.get("port", std::int64_t{1883});
  if (port < 1 || port > 65535) {
    t.fail("port", "must be in [1, 65535] (got " + std::to_string(port) + ")");
  }
  m.broker.port = static_cast<std::uint16_t>(port);
  m.client = t.get("client", net::host_client_name());
  if (auto why = net::check_file_name(m.client)) t.fail("client", *why);
  m.broker.client_id = t.get("client_id", std::string());
  m.rate_hz = t.get("rate_hz", 60.0);
  if (!(m.rate_hz >= 1 && m.rate_hz <= 60)) {
    t.fail("rate_hz", "must be in [1, 60] (got " + std::to_string(m.rate_hz) + ")");
  }
  const auto file = [&](std::string_view key) {
    const auto p = path_key(t, key, ctx, {});
    return p.empty() ? std::string() : p.string();
  };
  m.broker.ca_file = file("ca_file");
  m.broker.cert_file = file("cert_file");
  m.broker.key_file = file("key_file");
  m.broker.username = t.get("username", std::string());
  m.password_file = path_key(t, "password_file", ctx, {});
  if (!m.password_file.empty() && m.broker.username.empty())
    t.fail("password_file", "needs username");
  if (m.broker.cert_file.empty() != m.broker.key_file.empty())
    t.fail(m.broker.cert_file.empty() ? "key_file" : "cert_file",
           "cert_file and key_file go together");
  if (!m.broker.cert_file.empty() && m.broker.ca_file.empty())
    t.fail("cert_file", "needs ca_file (a client certificate is sent over TLS only)");
  m.broker.reconnect_min = std::chrono::seconds(1);
  m.broker.reconnect_max = std::chrono::seconds(10);
  c.mqtt = std::move(m);
  t.finish();
}

DaemonConfig read_root(const toml::table& root, const std::string& source,
                       const std::filesystem::path& base) {
  DaemonConfig c;
  c.file = source;
  TomlReader r(root, source);
  const drivers::OptionContext ctx{base};
  if (auto t = r.table("daemon")) read_daemon(*t, c, ctx);
  if (auto t = r.table("camera")) {
    read_camera(r, *t, c, ctx);
  } else {
    r.fail("", "missing table [camera]");
  }
  if (auto t = r.table("tracker")) {
    read_tracker(*t, c, ctx);
  } else {
    r.fail("", "missing table [tracker] (cube and camera files)");
  }
  if (auto t = r.table("buttons")) {
    read_buttons(r, *t, c, ctx);
  } else {
    r.fail("", "missing table [buttons]");
  }
  if (auto t = r.table("pipeline")) c.pipeline = pipeline::params_from_toml(*t);
  if (auto t = r.table("emit")) read_emit(*t, c);
  c.server.client = net::host_client_name();
  if (auto t = r.table("server")) read_server(*t, c, ctx);
  if (auto t = r.table("mqtt")) read_mqtt(*t, c, ctx);
  c.status_led = read_status_led(r, ctx);
  r.finish();
  return c;
}

}  // namespace

DaemonConfig load_config(const std::filesystem::path& path) {
  const toml::table root = parse_toml_file(path);
  const auto base = std::filesystem::absolute(path).parent_path();
  return read_root(root, path.string(), base);
}

emit::Frame emit_frame(const DaemonConfig& c, bool camera_has_world) {
  const emit::Frame camera = camera_has_world ? emit::Frame::World : emit::Frame::Camera;
  if (c.frame && *c.frame != camera) {
    throw std::runtime_error(
        c.file.string() + ": emit.frame: \"" + emit::to_string(*c.frame) +
        "\" but the camera file " + c.camera_file.string() +
        (camera_has_world ? " has [world_from_camera]: the poses are in the world frame"
                          : " has no [world_from_camera]: the poses are in the camera frame"));
  }
  return camera;
}

DaemonConfig parse_config(std::string_view text, const std::string& source,
                          const std::filesystem::path& base_dir) {
  const toml::table root = parse_toml_text(text, source);
  return read_root(root, source, base_dir);
}

}  // namespace wandrec::daemon
