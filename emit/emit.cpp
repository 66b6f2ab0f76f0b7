// SPDX-License-Identifier: MIT
#include "emit/emit.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/atomic_file.hpp"
#include "emit/text.hpp"

namespace wandrec::emit {
namespace {

constexpr std::pair<Format, const char*> kFormats[] = {
    {Format::Mrs, "mrs"}, {Format::Lua, "lua"}, {Format::Js, "js"},     {Format::Gltf, "gltf"},
    {Format::Glb, "glb"}, {Format::Bvh, "bvh"}, {Format::Json, "json"}, {Format::Csv, "csv"},
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

[[noreturn]] void bad(const std::string& what) {
  throw std::invalid_argument(what);
}

void check_finite(double v, const std::string& where) {
  if (!std::isfinite(v)) bad(where + " is not finite");
}

void check_finite(const Eigen::Vector3d& v, const std::string& where) {
  for (int i = 0; i < 3; ++i) check_finite(v[i], where);
}

void check_text(std::string_view s, const char* what) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) {
      bad(std::string(what) + " contains a control character at byte " + std::to_string(i));
    }
  }
}

}  // namespace

const char* to_string(Frame f) {
  return f == Frame::World ? "world" : "camera";
}

std::array<const char*, 3> axis_directions(Frame f) {
  if (f == Frame::World) return {"horizontal", "horizontal", "up"};
  return {"right", "down", "forward"};
}

Frame parse_frame(std::string_view s) {
  if (s == "camera") return Frame::Camera;
  if (s == "world") return Frame::World;
  bad("unknown frame '" + std::string(s) + "' (valid: camera, world)");
}

Eigen::Matrix3d yup_from_input(Frame f) {
  Eigen::Matrix3d m;
  if (f == Frame::World) {
    m << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  } else {
    m << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  }
  return m;
}

GltfSampling parse_gltf_sampling(std::string_view s) {
  if (s == "cubic") return {};
  constexpr std::string_view kLinear = "linear:";
  if (s.substr(0, kLinear.size()) == kLinear) {
    const std::string_view hz = s.substr(kLinear.size());
    double v = 0.0;
    const auto [end, ec] = std::from_chars(hz.data(), hz.data() + hz.size(), v);
    if (ec == std::errc() && end == hz.data() + hz.size() && std::isfinite(v) && v >= 1.0 &&
        v <= 10000.0) {
      return GltfSampling{v};
    }
  }
  bad("glTF sampling '" + std::string(s) + "' is not cubic or linear:HZ with HZ in 1..10000");
}

std::string to_string(const GltfSampling& s) {
  return s.cubic() ? std::string("cubic") : "linear:" + detail::num(s.rate_hz);
}

Eigen::Vector3d tag_colour(int id) {
  if (id < 0) return Eigen::Vector3d(0.5, 0.5, 0.5);
  // Hues a golden-ratio turn apart: neighbouring ids far apart on the wheel.
  const double h = std::fmod(id * 0.6180339887498949, 1.0) * 6.0;
  const double x = 1.0 - std::abs(std::fmod(h, 2.0) - 1.0);
  const int sector = static_cast<int>(h);
  const Eigen::Vector3d rgb = sector == 0   ? Eigen::Vector3d(1, x, 0)
                              : sector == 1 ? Eigen::Vector3d(x, 1, 0)
                              : sector == 2 ? Eigen::Vector3d(0, 1, x)
                              : sector == 3 ? Eigen::Vector3d(0, x, 1)
                              : sector == 4 ? Eigen::Vector3d(x, 0, 1)
                                            : Eigen::Vector3d(1, 0, x);
  return 0.1 + 0.8 * rgb.array();
}

const char* to_string(Format f) {
  for (const auto& [fmt, name] : kFormats) {
    if (fmt == f) return name;
  }
  return "unknown";
}

std::vector<Format> parse_formats(std::string_view list) {
  std::vector<Format> out;
  std::size_t pos = 0;
  while (true) {
    const std::size_t comma = list.find(',', pos);
    const std::string_view item = trim(
        list.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos));
    bool found = false;
    for (const auto& [fmt, name] : kFormats) {
      if (item == name) {
        found = true;
        bool seen = false;
        for (Format f : out) seen = seen || f == fmt;
        if (!seen) out.push_back(fmt);
      }
    }
    if (!found) {
      bad("unknown output format '" + std::string(item) + "' in '" + std::string(list) +
          "' (valid: mrs, lua, js, gltf, glb, bvh, json, csv)");
    }
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  return out;
}

void validate_name(std::string_view name) {
  if (name.empty()) bad("name is empty (use letters, digits, '_' and '-')");
  if (name.size() > 128) bad("name is longer than 128 characters");
  for (std::size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) {
      bad("name '" + std::string(name) + "' has an invalid character at position " +
          std::to_string(i + 1) + " (only letters, digits, '_' and '-'; no paths)");
    }
  }
}

void validate_input(const EmitInput& in) {
  validate_name(in.name);
  check_text(in.source, "source text");
  if (in.keyframes.empty()) bad("no keyframes to emit");
  check_finite(in.origin, "origin");
  check_finite(in.playback.start, "playback start");
  if (!std::isfinite(in.playback.time_scale) || !(in.playback.time_scale > 0.0)) {
    bad("playback time scale must be finite and > 0");
  }
  if (!std::isfinite(in.curve_rate_hz) || !(in.curve_rate_hz > 0.0)) {
    bad("curve sampling rate must be finite and > 0");
  }
  if (!std::isfinite(in.bvh_rate_hz) || !(in.bvh_rate_hz >= 1.0 && in.bvh_rate_hz <= 10000.0)) {
    bad("BVH frame rate must be in 1..10000 Hz");
  }
  if (!in.gltf_sampling.cubic() &&
      !(std::isfinite(in.gltf_sampling.rate_hz) && in.gltf_sampling.rate_hz >= 1.0 &&
        in.gltf_sampling.rate_hz <= 10000.0)) {
    bad("glTF bake rate must be in 1..10000 Hz");
  }
  if (!std::isfinite(in.mesh.edge_mm) || !(in.mesh.edge_mm > 0.0)) {
    bad("wand cube edge must be finite and > 0");
  }
  check_finite(in.start_time_s, "start time");
  for (std::size_t i = 0; i < in.keyframes.size(); ++i) {
    const auto& s = in.keyframes[i].s;
    const std::string where = "keyframe " + std::to_string(i);
    check_finite(s.t, where + " time");
    check_finite(s.p, where + " position");
    check_finite(s.v, where + " velocity");
    if (in.keyframes[i].v_in) check_finite(*in.keyframes[i].v_in, where + " incoming velocity");
    check_finite(Eigen::Vector3d(s.q.x(), s.q.y(), s.q.z()), where + " orientation");
    check_finite(s.q.w(), where + " orientation");
    if (std::abs(s.q.norm() - 1.0) > 1e-6) bad(where + " orientation is not a unit quaternion");
    if (i > 0 && !(s.t > in.keyframes[i - 1].s.t)) {
      bad(where + " time " + detail::num(s.t) + " is not after the previous keyframe's");
    }
  }
  const double span = in.keyframes.back().s.t - in.keyframes.front().s.t;
  if (span * in.curve_rate_hz > 1e7) bad("curve sampling would exceed 10 million samples");
  if (span * in.bvh_rate_hz > 1e7) bad("BVH would exceed 10 million frames");
  if (span * in.gltf_sampling.rate_hz > 1e7) bad("glTF bake would exceed 10 million samples");
}

std::vector<std::string> file_names(std::string_view name, Format f) {
  const std::string n(name);
  switch (f) {
    case Format::Mrs: return {n + ".mrs"};
    case Format::Lua: return {n + ".lua"};
    case Format::Js: return {n + ".js", n + ".cjs"};
    case Format::Gltf: return {n + ".gltf"};
    case Format::Glb: return {n + ".glb"};
    case Format::Bvh: return {n + ".bvh"};
    case Format::Json: return {n + ".json"};
    case Format::Csv: return {n + ".keyframes.csv", n + ".curve.csv"};
  }
  return {};
}

double method_time(const Playback& call, double t_first, double t_last, double now) {
  double d = (now - call.start) * call.time_scale;
  const double duration = t_last - t_first;
  if (call.loop && duration > 0.0) {
    d = std::fmod(d, duration);
    if (d < 0.0) d += duration;
  }
  return t_first + d;
}

std::vector<double> curve_times(const EmitInput& in) {
  std::vector<double> out;
  const double t0 = in.keyframes.front().s.t;
  const double t1 = in.keyframes.back().s.t;
  for (std::size_t i = 0;; ++i) {
    const double t = t0 + static_cast<double>(i) / in.curve_rate_hz;
    if (!(t < t1)) break;
    out.push_back(t);
  }
  out.push_back(t1);
  return out;
}

EmitInput input_from(const pipeline::Result& r, std::string name, std::string source,
                     const EmitSettings& settings) {
  EmitInput in;
  static_cast<EmitSettings&>(in) = settings;
  in.name = std::move(name);
  in.keyframes = r.keyframes;
  in.origin = r.origin;
  in.relative = r.relative;
  in.source = std::move(source);
  in.start_time_s = r.start_time_s;
  return in;
}

std::vector<std::filesystem::path> emit_files(const EmitInput& in,
                                              const std::vector<Format>& formats,
                                              const std::filesystem::path& dir) {
  validate_input(in);
  if (formats.empty()) bad("no output format selected");
  std::vector<std::pair<std::filesystem::path, std::string>> files;
  for (Format f : formats) {
    const auto names = file_names(in.name, f);
    switch (f) {
      case Format::Mrs: files.emplace_back(dir / names[0], render_mrs(in)); break;
      case Format::Lua: files.emplace_back(dir / names[0], render_lua(in)); break;
      case Format::Js:
        files.emplace_back(dir / names[0], render_js(in));
        files.emplace_back(dir / names[1], render_cjs(in));
        break;
      case Format::Gltf: files.emplace_back(dir / names[0], render_gltf(in)); break;
      case Format::Glb: files.emplace_back(dir / names[0], render_glb(in)); break;
      case Format::Bvh: files.emplace_back(dir / names[0], render_bvh(in)); break;
      case Format::Json: files.emplace_back(dir / names[0], render_json(in)); break;
      case Format::Csv:
        files.emplace_back(dir / names[0], render_csv_keyframes(in));
        files.emplace_back(dir / names[1], render_csv_curve(in));
        break;
    }
  }
  if (!dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec)
      throw std::runtime_error("cannot create output directory " + dir.string() + ": " +
                               ec.message());
  }
  std::vector<std::filesystem::path> written;
  for (const auto& [path, content] : files) {
    write_file_atomic(path, content);
    written.push_back(path);
  }
  return written;
}

}  // namespace wandrec::emit
