// SPDX-License-Identifier: MIT
#include "pipeline/params.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include "common/number_format.hpp"

namespace wandrec::pipeline {
namespace {

double parse_number(std::string_view s, std::string_view what, std::string_view whole) {
  double v = 0.0;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v)) {
    throw std::invalid_argument("section '" + std::string(whole) + "': " + std::string(what) +
                                " is not a number");
  }
  return v;
}

}  // namespace

std::string section_problem(const Section& s) {
  if (!(s.end > s.start)) return "end must be greater than start";
  if (s.start < 0.0) return "start must be >= 0";
  if (s.degree < 0 || s.degree > kMaxDegree) {
    return "degree must be in 0.." + std::to_string(kMaxDegree);
  }
  return {};
}

const char* to_string(Method m) {
  return m == Method::Paper ? "paper" : "auto";
}

Method method_from_string(std::string_view s) {
  if (s == "auto") return Method::Auto;
  if (s == "paper") return Method::Paper;
  throw std::invalid_argument("method: expected \"auto\" or \"paper\", got \"" + std::string(s) +
                              "\"");
}

Params defaults_for(Method m) {
  Params p;
  if (m == Method::Paper) {
    p.method = Method::Paper;
    p.rd_mm_s = 50.0;
    p.tolerance_mm = 0.0;
    p.angle_tolerance_deg = 0.0;
    p.auto_smoothing = false;
  }
  return p;
}

const char* to_string(InflectionTest t) {
  switch (t) {
    case InflectionTest::Turn: return "turn";
    case InflectionTest::VelocityChange: return "velocity_change";
    case InflectionTest::Literal: return "literal";
  }
  return "turn";
}

InflectionTest inflection_test_from_string(std::string_view s) {
  if (s == "turn") return InflectionTest::Turn;
  if (s == "velocity_change" || s == "velocity-change") return InflectionTest::VelocityChange;
  if (s == "literal") return InflectionTest::Literal;
  throw std::invalid_argument(
      "inflection: expected \"turn\", \"velocity_change\" or \"literal\", got \"" + std::string(s) +
      "\"");
}

Section parse_section(std::string_view text) {
  const auto c1 = text.find(':');
  const auto c2 = c1 == std::string_view::npos ? c1 : text.find(':', c1 + 1);
  if (c2 == std::string_view::npos || text.find(':', c2 + 1) != std::string_view::npos) {
    throw std::invalid_argument("section '" + std::string(text) +
                                "': expected START:END:DEGREE (e.g. 0.0:2.9:15)");
  }
  Section s;
  s.start = parse_number(text.substr(0, c1), "START", text);
  s.end = parse_number(text.substr(c1 + 1, c2 - c1 - 1), "END", text);
  const std::string_view d = text.substr(c2 + 1);
  auto [ptr, ec] = std::from_chars(d.data(), d.data() + d.size(), s.degree);
  if (d.empty() || ec != std::errc() || ptr != d.data() + d.size()) {
    throw std::invalid_argument("section '" + std::string(text) + "': DEGREE is not an integer");
  }
  if (auto msg = section_problem(s); !msg.empty()) {
    throw std::invalid_argument("section '" + std::string(text) + "': " + msg);
  }
  return s;
}

std::optional<ParamError> find_problem(const Params& p) {
  auto bad = [](const char* key, const std::string& msg) { return ParamError(key, msg); };
  if (!(p.rd_mm_s > 0.0) || !std::isfinite(p.rd_mm_s)) {
    return bad("rd", "must be a finite number > 0 mm/s (got " + describe_double(p.rd_mm_s) + ")");
  }
  if (!(p.rk_deg > 0.0 && p.rk_deg <= 180.0)) {
    return bad("rk", "must be in (0, 180] degrees (got " + describe_double(p.rk_deg) + ")");
  }
  for (std::size_t i = 0; i < p.sections.size(); ++i) {
    if (auto msg = section_problem(p.sections[i]); !msg.empty()) {
      return ParamError("sections[" + std::to_string(i) + "]", msg);
    }
  }
  if (!std::isfinite(p.section_length_s) ||
      !(p.section_length_s == 0.0 || p.section_length_s >= kMinSectionLength)) {
    return bad("section_length",
               "must be 0 (automatic, see auto_smoothing) or a length of at least " +
                   format_double(kMinSectionLength) + " s (got " +
                   describe_double(p.section_length_s) + ")");
  }
  if (p.section_degree < 0 || p.section_degree > kMaxDegree) {
    return bad("section_degree", "must be in 0.." + std::to_string(kMaxDegree) + " (got " +
                                     std::to_string(p.section_degree) + ")");
  }
  if (p.joint_continuity < 0 || p.joint_continuity > 3) {
    return bad("joint_continuity", "must be 0..3 (got " + std::to_string(p.joint_continuity) + ")");
  }
  if (!(p.inflection_tolerance_deg >= 0.0 && p.inflection_tolerance_deg < 90.0)) {
    return bad("inflection_tolerance", "must be in [0, 90) degrees (got " +
                                           describe_double(p.inflection_tolerance_deg) + ")");
  }
  if (!(p.tolerance_mm >= 0.0) || !std::isfinite(p.tolerance_mm)) {
    return bad("tolerance", "must be a finite number >= 0 mm, 0 = off (got " +
                                describe_double(p.tolerance_mm) + ")");
  }
  if (!(p.angle_tolerance_deg >= 0.0 && p.angle_tolerance_deg < 180.0)) {
    return bad("angle_tolerance_deg", "must be in [0, 180) degrees, 0 = off (got " +
                                          describe_double(p.angle_tolerance_deg) + ")");
  }
  if (!(p.break_sigma > 0.0) || !std::isfinite(p.break_sigma)) {
    return bad("break_sigma", "must be a finite number > 0 standard errors (got " +
                                  describe_double(p.break_sigma) + ")");
  }
  if (!(p.break_jump_mm_s >= 0.0) || !std::isfinite(p.break_jump_mm_s)) {
    return bad("break_jump", "must be a finite number >= 0 mm/s (got " +
                                 describe_double(p.break_jump_mm_s) + ")");
  }
  if (!(p.break_stop_mm_s >= 0.0) || !std::isfinite(p.break_stop_mm_s)) {
    return bad("break_stop_speed", "must be a finite number >= 0 mm/s, 0 = no stop-and-go (got " +
                                       describe_double(p.break_stop_mm_s) + ")");
  }
  if (!(p.break_stop_s > 0.0) || !std::isfinite(p.break_stop_s)) {
    return bad("break_stop_time",
               "must be a finite number > 0 seconds (got " + describe_double(p.break_stop_s) + ")");
  }
  return std::nullopt;
}

void validate(const Params& p) {
  if (auto e = find_problem(p)) throw *e;
}

}  // namespace wandrec::pipeline
