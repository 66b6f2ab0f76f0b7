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

void validate(const Params& p) {
  auto bad = [](const std::string& key, const std::string& msg) {
    throw std::invalid_argument(key + ": " + msg);
  };
  if (!(p.rd_mm_s > 0.0)) bad("rd", "must be > 0 (got " + format_double(p.rd_mm_s) + ")");
  if (!(p.rk_deg > 0.0 && p.rk_deg <= 180.0)) {
    bad("rk", "must be in (0, 180] degrees (got " + format_double(p.rk_deg) + ")");
  }
  for (std::size_t i = 0; i < p.sections.size(); ++i) {
    if (auto msg = section_problem(p.sections[i]); !msg.empty()) {
      bad("sections[" + std::to_string(i) + "]", msg);
    }
  }
  if (!(p.section_length_s >= 0.0) || !std::isfinite(p.section_length_s)) {
    bad("section_length", "must be >= 0 seconds");
  }
  if (p.section_degree < 0 || p.section_degree > kMaxDegree) {
    bad("section_degree", "must be in 0.." + std::to_string(kMaxDegree));
  }
  if (p.joint_continuity < 0 || p.joint_continuity > 3) bad("joint_continuity", "must be 0..3");
  if (!(p.inflection_tolerance_deg >= 0.0 && p.inflection_tolerance_deg < 90.0)) {
    bad("inflection_tolerance", "must be in [0, 90) degrees");
  }
  if (!(p.tolerance_mm >= 0.0) || !std::isfinite(p.tolerance_mm)) {
    bad("tolerance", "must be >= 0 mm (0 = off)");
  }
  if (!(p.angle_tolerance_deg >= 0.0 && p.angle_tolerance_deg < 180.0)) {
    bad("angle_tolerance_deg", "must be in [0, 180) degrees (0 = off)");
  }
  if (!(p.break_sigma > 0.0) || !std::isfinite(p.break_sigma)) {
    bad("break_sigma", "must be > 0 standard errors");
  }
  if (!(p.break_jump_mm_s >= 0.0) || !std::isfinite(p.break_jump_mm_s)) {
    bad("break_jump", "must be >= 0 mm/s");
  }
  if (!(p.break_stop_mm_s >= 0.0) || !std::isfinite(p.break_stop_mm_s)) {
    bad("break_stop_speed", "must be >= 0 mm/s (0 = no stop-and-go)");
  }
  if (!(p.break_stop_s > 0.0) || !std::isfinite(p.break_stop_s)) {
    bad("break_stop_time", "must be > 0 seconds");
  }
}

}  // namespace wandrec::pipeline
