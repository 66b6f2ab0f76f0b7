// SPDX-License-Identifier: MIT
// JSON documents of the studio API (api_json.hpp).
#include "studio/api_json.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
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

// Appends `v` rounded to `decimals` fixed decimals without trailing zeros
// (-0 written as 0), or exactly (shortest round-trip) when decimals < 0.
// Non-finite values become null.
void append_number(std::string& out, double v, int decimals) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[64];
  static constexpr double kScale[] = {1, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9};
  if (decimals >= 0 && decimals <= 9 && std::abs(v) * kScale[decimals] < 9e15) {
    // The digits as one integer: much faster than formatting the double.
    const long long scaled = std::llround(v * kScale[decimals]);
    const unsigned long long mag =
        scaled < 0 ? 0ULL - static_cast<unsigned long long>(scaled) : scaled;
    char* p = buf;
    if (scaled < 0) *p++ = '-';
    const auto scale = static_cast<unsigned long long>(kScale[decimals]);
    p = std::to_chars(p, buf + sizeof buf, mag / scale).ptr;
    unsigned long long frac = mag % scale;
    if (frac != 0) {
      int width = decimals;
      while (frac % 10 == 0) {
        frac /= 10;
        --width;
      }
      *p++ = '.';
      char* end = p + width;
      for (char* q = end; q != p; frac /= 10) *--q = static_cast<char>('0' + frac % 10);
      p = end;
    }
    out.append(buf, p);
    return;
  }
  const auto r = decimals < 0
                     ? std::to_chars(buf, buf + sizeof buf, v)
                     : std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
  std::string_view text(buf, static_cast<std::size_t>(r.ptr - buf));
  if (decimals > 0) {  // no trailing zeros, as above
    text.remove_suffix(text.size() - 1 - text.find_last_not_of('0'));
    if (text.ends_with('.')) text.remove_suffix(1);
  }
  if (text.starts_with('-') && text.find_first_not_of("-0.") == std::string_view::npos)
    text.remove_prefix(1);
  out += text;
}

// "name":[f(0),...,f(n-1)]
template <class F>
void append_column(std::string& out, const char* name, std::size_t n, int decimals, F&& f) {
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

// {"count": n, ["index": rows,] t, x, y, z, vx, vy, vz, rx, ry, rz (Euler
// x-y-z, degrees)}: every sample, or the samples `rows` (with "index").
void append_dense(std::string& out, const pipeline::Samples& s,
                  const std::vector<Eigen::Vector3d>& euler, const std::vector<std::size_t>* rows) {
  const std::size_t n = rows ? rows->size() : s.size();
  const auto at = [&](std::size_t i) { return rows ? (*rows)[i] : i; };
  out += "{\"count\":" + std::to_string(s.size()) + ',';
  if (rows) {
    append_column(out, "index", n, 0, [&](std::size_t i) { return static_cast<double>(at(i)); });
    out += ',';
  }
  append_column(out, "t", n, kTime, [&](std::size_t i) { return s[at(i)].t; });
  const char* pos[] = {"x", "y", "z"};
  const char* vel[] = {"vx", "vy", "vz"};
  const char* rot[] = {"rx", "ry", "rz"};
  for (int a = 0; a < 3; ++a) {
    out += ',';
    append_column(out, pos[a], n, kPos, [&](std::size_t i) { return s[at(i)].p[a]; });
  }
  for (int a = 0; a < 3; ++a) {
    out += ',';
    append_column(out, vel[a], n, kVel, [&](std::size_t i) { return s[at(i)].v[a]; });
  }
  for (int a = 0; a < 3; ++a) {
    out += ',';
    append_column(out, rot[a], n, kDeg, [&](std::size_t i) { return euler[at(i)][a]; });
  }
  out += '}';
}

// The decimated rows of both layers (see result_json), or nothing when the
// layers go whole: rows into the input (reproduced) and into the optimised
// samples.
struct DisplayRows {
  std::vector<std::size_t> input, kept;
};

std::optional<DisplayRows> display_rows(const pipeline::Result& r,
                                        const std::vector<Eigen::Vector3d>& rep_euler,
                                        const std::vector<Eigen::Vector3d>& opt_euler,
                                        std::size_t buckets) {
  const std::size_t n = r.reproduced.size();
  const std::size_t m = r.optimized.size();
  if (buckets == 0 || n <= 2 * buckets) return std::nullopt;
  // The input index of every optimised sample: the input without its outliers.
  std::vector<std::size_t> outliers = r.outlier_indices;
  std::sort(outliers.begin(), outliers.end());
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<std::size_t> kept_of(n, kNone), input_of;
  input_of.reserve(m);
  for (std::size_t i = 0, o = 0; i < n; ++i) {
    if (o < outliers.size() && outliers[o] == i) {
      ++o;
      continue;
    }
    kept_of[i] = input_of.size();
    input_of.push_back(i);
  }
  if (input_of.size() != m) return std::nullopt;  // not aligned: send both whole

  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::vector<double>> columns(18, std::vector<double>(n, nan));
  for (std::size_t i = 0; i < n; ++i) {
    const pipeline::Sample& s = r.reproduced[i];
    for (int a = 0; a < 3; ++a) {
      columns[a][i] = s.p[a];
      columns[3 + a][i] = s.v[a];
      columns[6 + a][i] = rep_euler[i][a];
    }
  }
  for (std::size_t j = 0; j < m; ++j) {
    const pipeline::Sample& s = r.optimized[j];
    const std::size_t i = input_of[j];
    for (int a = 0; a < 3; ++a) {
      columns[9 + a][i] = s.p[a];
      columns[12 + a][i] = s.v[a];
      columns[15 + a][i] = opt_euler[j][a];
    }
  }
  std::vector<std::size_t> keep = outliers;
  const auto keep_kept = [&](std::size_t j) {
    if (j < m) keep.push_back(input_of[j]);
  };
  for (const pipeline::Keyframe& k : r.keyframes) keep_kept(k.index);
  for (const pipeline::SectionFit& f : r.sections) {
    if (f.count == 0) continue;
    keep_kept(f.first);
    keep_kept(f.first + f.count - 1);
  }
  DisplayRows rows;
  rows.input = display_indices(columns, n, buckets, keep);
  for (std::size_t i : rows.input)
    if (kept_of[i] != kNone) rows.kept.push_back(kept_of[i]);
  return rows;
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

std::vector<std::size_t> display_indices(const std::vector<std::vector<double>>& columns,
                                         std::size_t n, std::size_t buckets,
                                         const std::vector<std::size_t>& keep) {
  std::vector<std::size_t> all(n);
  for (std::size_t i = 0; i < n; ++i) all[i] = i;
  if (buckets == 0 || n <= 2 * buckets) return all;
  for (const std::vector<double>& c : columns)
    if (c.size() != n) throw std::invalid_argument("display_indices: a column of another length");
  std::vector<char> mark(n, 0);
  mark[0] = mark[n - 1] = 1;
  for (std::size_t i : keep)
    if (i < n) mark[i] = 1;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t lo = b * n / buckets;
    const std::size_t hi = (b + 1) * n / buckets;
    mark[lo] = 1;
    for (const std::vector<double>& c : columns) {
      std::size_t lo_at = n, hi_at = n;
      for (std::size_t i = lo; i < hi; ++i) {
        const double v = c[i];
        if (std::isnan(v)) continue;
        if (lo_at == n || v < c[lo_at]) lo_at = i;
        if (hi_at == n || v > c[hi_at]) hi_at = i;
      }
      if (lo_at < n) mark[lo_at] = mark[hi_at] = 1;
    }
  }
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < n; ++i)
    if (mark[i]) rows.push_back(i);
  return rows;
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

std::vector<Eigen::Vector3d> euler_deg(const pipeline::Samples& s) {
  std::vector<Eigen::Vector3d> e(s.size());
  for (std::size_t i = 0; i < s.size(); ++i)
    e[i] = pipeline::euler_from_quaternion(s[i].q) * kDegPerRad;
  return e;
}

std::string result_json(const pipeline::Result& r, const pipeline::Params& params,
                        double pipeline_ms, std::size_t buckets,
                        const std::vector<Eigen::Vector3d>* optimized_euler) {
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
  std::vector<Eigen::Vector3d> own_euler;
  if (!optimized_euler || optimized_euler->size() != r.optimized.size()) {
    own_euler = euler_deg(r.optimized);
    optimized_euler = &own_euler;
  }
  const std::vector<Eigen::Vector3d>& opt_euler = *optimized_euler;
  const std::vector<Eigen::Vector3d> rep_euler = euler_deg(r.reproduced);
  const std::optional<DisplayRows> rows = display_rows(r, rep_euler, opt_euler, buckets);
  const pipeline::Keyframes& k = r.keyframes;
  const std::size_t n = k.size();

  std::string out = head.dump();
  out.pop_back();  // the closing brace; the dense parts follow
  // About 10 characters a dense number (11 a row), 24 an exact one (16 a
  // keyframe): one allocation.
  const std::size_t dense_rows =
      rows ? rows->input.size() + rows->kept.size() : r.optimized.size() + r.reproduced.size();
  out.reserve(out.size() + std::size_t{110} * dense_rows + std::size_t{384} * n + 256);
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
  append_dense(out, r.optimized, opt_euler, rows ? &rows->kept : nullptr);
  out += ",\"reproduced\":";
  append_dense(out, r.reproduced, rep_euler, rows ? &rows->input : nullptr);
  out += '}';
  return out;
}

}  // namespace wandrec::studio
