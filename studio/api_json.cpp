// SPDX-License-Identifier: MIT
// JSON documents of the studio API (api_json.hpp).
#include "studio/api_json.hpp"

#include <charconv>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "pipeline/io/params_io.hpp"
#include "pipeline/io/report.hpp"
#include "pipeline/orientation.hpp"

namespace wandrec::studio {
namespace {

using nlohmann::json;

double number(const json& j, const std::string& key) {
  if (!j.is_number()) throw std::invalid_argument("parameter " + key + ": expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw std::invalid_argument("parameter " + key + ": not finite");
  return v;
}

int integer(const json& j, const std::string& key) {
  const double v = number(j, key);
  if (v != std::floor(v) || std::abs(v) > 1e6)
    throw std::invalid_argument("parameter " + key + ": expected an integer");
  return static_cast<int>(v);
}

bool boolean(const json& j, const std::string& key) {
  if (!j.is_boolean()) throw std::invalid_argument("parameter " + key + ": expected true or false");
  return j.get<bool>();
}

// Appends `v` with `decimals` fixed decimals (-0 written as 0), or exactly
// (shortest round-trip) when decimals < 0. Non-finite values become null.
void append_number(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[64];
  const auto r = decimals < 0
                     ? std::to_chars(buf, buf + sizeof buf, v)
                     : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  std::string_view text(buf, static_cast<std::size_t>(r.ptr - buf));
  if (text.starts_with('-') && text.find_first_not_of("-0.") == std::string_view::npos)
    text.remove_prefix(1);
  out += text;
}

// "name":[f(0),...,f(n-1)]
void append_column(std::string& out, const char* name, std::size_t n, int decimals,
                   const std::function<double(std::size_t)>& f) {
  out += '"';
  out += name;
  out += "\":[";
  for (std::size_t i = 0; i < n; ++i) {
    if (i) out += ',';
    append_number(out, f(i), decimals);
  }
  out += ']';
}

constexpr int kTime = 6, kPos = 4, kVel = 3, kDeg = 4, kExact = -1;
constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;

// Columns t, x, y, z, vx, vy, vz, rx, ry, rz (Euler x-y-z, degrees).
void append_dense(std::string& out, const pipeline::Samples& s) {
  const std::size_t n = s.size();
  std::vector<Eigen::Vector3d> euler(n);
  for (std::size_t i = 0; i < n; ++i)
    euler[i] = pipeline::euler_from_quaternion(s[i].q) * kDegPerRad;
  out += '{';
  append_column(out, "t", n, kTime, [&](std::size_t i) { return s[i].t; });
  const char* pos[] = {"x", "y", "z"};
  const char* vel[] = {"vx", "vy", "vz"};
  const char* rot[] = {"rx", "ry", "rz"};
  for (int a = 0; a < 3; ++a) {
    out += ',';
    append_column(out, pos[a], n, kPos, [&](std::size_t i) { return s[i].p[a]; });
  }
  for (int a = 0; a < 3; ++a) {
    out += ',';
    append_column(out, vel[a], n, kVel, [&](std::size_t i) { return s[i].v[a]; });
  }
  for (int a = 0; a < 3; ++a) {
    out += ',';
    append_column(out, rot[a], n, kDeg, [&](std::size_t i) { return euler[i][a]; });
  }
  out += '}';
}

}  // namespace

pipeline::Params params_from_json(const json& j, const pipeline::Params& base) {
  if (!j.is_object()) throw std::invalid_argument("parameters: expected a JSON object");
  pipeline::Params p = base;
  for (const auto& [key, v] : j.items()) {
    if (key == "method") {
      if (!v.is_string()) throw std::invalid_argument("parameter method: expected a string");
      p.method = pipeline::method_from_string(v.get<std::string>());
    } else if (key == "rd") {
      p.rd_mm_s = number(v, key);
    } else if (key == "rk") {
      p.rk_deg = number(v, key);
    } else if (key == "section_length") {
      p.section_length_s = number(v, key);
    } else if (key == "auto_smoothing") {
      p.auto_smoothing = boolean(v, key);
    } else if (key == "section_degree") {
      p.section_degree = integer(v, key);
    } else if (key == "joint_continuity") {
      p.joint_continuity = integer(v, key);
    } else if (key == "smooth_orientation") {
      p.smooth_orientation = boolean(v, key);
    } else if (key == "inflection") {
      if (!v.is_string()) throw std::invalid_argument("parameter inflection: expected a string");
      p.inflection = pipeline::inflection_test_from_string(v.get<std::string>());
    } else if (key == "inflection_tolerance") {
      p.inflection_tolerance_deg = number(v, key);
    } else if (key == "tolerance") {
      p.tolerance_mm = number(v, key);
    } else if (key == "angle_tolerance_deg") {
      p.angle_tolerance_deg = number(v, key);
    } else if (key == "world") {
      p.world = boolean(v, key);
    } else if (key == "breaks") {
      p.breaks = boolean(v, key);
    } else if (key == "break_sigma") {
      p.break_sigma = number(v, key);
    } else if (key == "break_jump") {
      p.break_jump_mm_s = number(v, key);
    } else if (key == "break_stop_speed") {
      p.break_stop_mm_s = number(v, key);
    } else if (key == "break_stop_time") {
      p.break_stop_s = number(v, key);
    } else if (key == "sections") {
      if (!v.is_array()) throw std::invalid_argument("parameter sections: expected an array");
      p.sections.clear();
      for (std::size_t i = 0; i < v.size(); ++i) {
        const json& s = v[i];
        const std::string where = "sections[" + std::to_string(i) + "]";
        if (!s.is_object() || !s.contains("start") || !s.contains("end") || !s.contains("degree"))
          throw std::invalid_argument("parameter " + where + ": expected {start, end, degree}");
        p.sections.push_back({number(s["start"], where + ".start"),
                              number(s["end"], where + ".end"),
                              integer(s["degree"], where + ".degree")});
      }
    } else {
      throw std::invalid_argument("unknown parameter " + key);
    }
  }
  pipeline::validate(p);
  return p;
}

std::string samples_json(const pipeline::Samples& s) {
  const std::size_t n = s.size();
  std::string out = "{";
  append_column(out, "t", n, kTime, [&](std::size_t i) { return s[i].t; });
  const char* pos[] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    out += ',';
    append_column(out, pos[a], n, kPos, [&](std::size_t i) { return s[i].p[a]; });
  }
  const char* quat[] = {"qw", "qx", "qy", "qz"};
  for (int a = 0; a < 4; ++a) {
    out += ',';
    append_column(out, quat[a], n, 7, [&](std::size_t i) {
      const Eigen::Quaterniond& q = s[i].q;
      return a == 0 ? q.w() : a == 1 ? q.x() : a == 2 ? q.y() : q.z();
    });
  }
  out += '}';
  return out;
}

std::string result_json(const pipeline::Result& r, const pipeline::Params& params,
                        double pipeline_ms) {
  json head;
  head["metrics"] = pipeline::metrics_json(r.metrics);
  head["sections"] = pipeline::sections_json(r);
  head["outliers"] = r.outlier_indices;
  head["origin"] = {r.origin.x(), r.origin.y(), r.origin.z()};
  head["relative"] = r.relative;
  head["start_time_s"] = r.start_time_s;
  head["warnings"] = r.warnings;
  head["parameters"] = pipeline::params_to_json(params);
  head["pipeline_ms"] = pipeline_ms;
  std::string out = head.dump();
  out.pop_back();  // the closing brace; the dense parts follow

  const pipeline::Keyframes& k = r.keyframes;
  const std::size_t n = k.size();
  out += ",\"keyframes\":{";
  append_column(out, "t", n, kExact, [&](std::size_t i) { return k[i].s.t; });
  // v leaves the keyframe, vi arrives at it (they differ at a velocity break).
  const char* names[] = {"x", "y", "z", "vx", "vy", "vz", "vix", "viy", "viz"};
  for (int a = 0; a < 9; ++a) {
    out += ',';
    append_column(out, names[a], n, kExact, [&](std::size_t i) {
      return a < 3   ? k[i].s.p[a]
             : a < 6 ? k[i].s.v[a - 3]
                     : pipeline::incoming_velocity(k[i])[a - 6];
    });
  }
  const char* quat[] = {"qw", "qx", "qy", "qz"};
  for (int a = 0; a < 4; ++a) {
    out += ',';
    append_column(out, quat[a], n, kExact, [&](std::size_t i) {
      const Eigen::Quaterniond& q = k[i].s.q;
      return a == 0 ? q.w() : a == 1 ? q.x() : a == 2 ? q.y() : q.z();
    });
  }
  out += ',';
  append_column(out, "index", n, 0, [&](std::size_t i) { return static_cast<double>(k[i].index); });
  json reasons = json::array();
  for (const pipeline::Keyframe& kf : k) reasons.push_back(pipeline::to_string(kf.reason));
  out += ",\"reason\":" + reasons.dump() + "}";
  out += ",\"optimized\":";
  append_dense(out, r.optimized);
  out += ",\"reproduced\":";
  append_dense(out, r.reproduced);
  out += '}';
  return out;
}

}  // namespace wandrec::studio
