// SPDX-License-Identifier: MIT
#include "pipeline/io/params_io.hpp"

#include <stdexcept>

#include "common/number_format.hpp"

namespace wandrec::pipeline {

Params params_from_toml(wandrec::TomlReader& table) {
  Params p;
  auto positive = [&](std::string_view key, double v) {
    if (!(v > 0.0)) table.fail(key, "must be > 0 (got " + format_double(v) + ")");
    return v;
  };
  p.rd_mm_s = positive("rd", table.get("rd", p.rd_mm_s));
  p.rk_deg = table.get("rk", p.rk_deg);
  if (!(p.rk_deg > 0.0 && p.rk_deg <= 180.0)) {
    table.fail("rk", "must be in (0, 180] degrees (got " + format_double(p.rk_deg) + ")");
  }
  if (const toml::array* a = table.array("sections")) {
    for (std::size_t i = 0; i < a->size(); ++i) {
      const toml::node& n = *a->get(i);
      const std::string key = "sections[" + std::to_string(i) + "]";
      Section s;
      if (const auto* str = n.as_string()) {
        try {
          s = parse_section(str->get());
        } catch (const std::invalid_argument& e) {
          table.fail_at(n, key, e.what());
        }
      } else if (const auto* t = n.as_table()) {
        TomlReader st(*t, table.source(), table.full_key(key));
        auto need = [&](std::string_view k) {
          auto v = st.get_double(k);
          if (!v) st.fail("", "missing key '" + std::string(k) + "'");
          return *v;
        };
        s.start = need("start");
        s.end = need("end");
        auto d = st.get_int("degree");
        if (!d) st.fail("", "missing key 'degree'");
        if (*d < 0 || *d > kMaxDegree) {
          st.fail("degree", "must be in 0.." + std::to_string(kMaxDegree));
        }
        s.degree = static_cast<int>(*d);
        st.finish();
      } else {
        table.fail_at(n, key, "expected \"START:END:DEGREE\" or {start=, end=, degree=}");
      }
      if (auto msg = section_problem(s); !msg.empty()) table.fail_at(n, key, msg);
      p.sections.push_back(s);
    }
  }
  p.section_length_s = table.get("section_length", p.section_length_s);
  if (!(p.section_length_s >= 0.0)) table.fail("section_length", "must be >= 0 seconds");
  p.section_degree = table.get("section_degree", p.section_degree);
  if (p.section_degree < 0 || p.section_degree > kMaxDegree) {
    table.fail("section_degree", "must be in 0.." + std::to_string(kMaxDegree));
  }
  p.joint_continuity = table.get("joint_continuity", p.joint_continuity);
  if (p.joint_continuity < 0 || p.joint_continuity > 3)
    table.fail("joint_continuity", "must be 0..3");
  p.smooth_orientation = table.get("smooth_orientation", p.smooth_orientation);
  if (auto s = table.get_string("inflection")) {
    try {
      p.inflection = inflection_test_from_string(*s);
    } catch (const std::invalid_argument& e) {
      table.fail("inflection", std::string(e.what()).substr(std::string("inflection: ").size()));
    }
  }
  p.inflection_tolerance_deg = table.get("inflection_tolerance", p.inflection_tolerance_deg);
  if (!(p.inflection_tolerance_deg >= 0.0 && p.inflection_tolerance_deg < 90.0)) {
    table.fail("inflection_tolerance", "must be in [0, 90) degrees");
  }
  p.tolerance_mm = table.get("tolerance", p.tolerance_mm);
  if (!(p.tolerance_mm >= 0.0)) table.fail("tolerance", "must be >= 0 mm (0 = off)");
  p.angle_tolerance_deg = table.get("angle_tolerance_deg", p.angle_tolerance_deg);
  if (!(p.angle_tolerance_deg >= 0.0 && p.angle_tolerance_deg < 180.0)) {
    table.fail("angle_tolerance_deg", "must be in [0, 180) degrees (0 = off)");
  }
  p.world = table.get("world", p.world);
  p.breaks = table.get("breaks", p.breaks);
  p.break_sigma = positive("break_sigma", table.get("break_sigma", p.break_sigma));
  p.break_jump_mm_s = table.get("break_jump", p.break_jump_mm_s);
  if (!(p.break_jump_mm_s >= 0.0)) table.fail("break_jump", "must be >= 0 mm/s");
  p.break_stop_mm_s = table.get("break_stop_speed", p.break_stop_mm_s);
  if (!(p.break_stop_mm_s >= 0.0)) {
    table.fail("break_stop_speed", "must be >= 0 mm/s (0 = no stop-and-go)");
  }
  p.break_stop_s = positive("break_stop_time", table.get("break_stop_time", p.break_stop_s));
  table.finish();
  return p;
}

nlohmann::json params_to_json(const Params& p) {
  nlohmann::json j;
  j["rd"] = p.rd_mm_s;
  j["rk"] = p.rk_deg;
  nlohmann::json secs = nlohmann::json::array();
  for (const Section& s : p.sections) {
    secs.push_back({{"start", s.start}, {"end", s.end}, {"degree", s.degree}});
  }
  j["sections"] = secs;
  j["section_length"] = p.section_length_s;
  j["section_degree"] = p.section_degree;
  j["joint_continuity"] = p.joint_continuity;
  j["smooth_orientation"] = p.smooth_orientation;
  j["inflection"] = to_string(p.inflection);
  j["inflection_tolerance"] = p.inflection_tolerance_deg;
  j["tolerance"] = p.tolerance_mm;
  j["angle_tolerance_deg"] = p.angle_tolerance_deg;
  j["world"] = p.world;
  j["breaks"] = p.breaks;
  j["break_sigma"] = p.break_sigma;
  j["break_jump"] = p.break_jump_mm_s;
  j["break_stop_speed"] = p.break_stop_mm_s;
  j["break_stop_time"] = p.break_stop_s;
  return j;
}

}  // namespace wandrec::pipeline
