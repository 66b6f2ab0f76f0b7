// SPDX-License-Identifier: MIT
#include "pipeline/io/params_io.hpp"

#include <stdexcept>

namespace wandrec::pipeline {

Params params_from_toml(wandrec::TomlReader& table, std::optional<Method> method) {
  Method m = Method::Auto;
  if (auto s = table.get_string("method")) {
    try {
      m = method_from_string(*s);
    } catch (const std::invalid_argument& e) {
      table.fail("method", std::string(e.what()).substr(std::string("method: ").size()));
    }
  }
  Params p = defaults_for(method.value_or(m));
  p.rd_mm_s = table.get("rd", p.rd_mm_s);
  p.rk_deg = table.get("rk", p.rk_deg);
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
  p.auto_smoothing = table.get("auto_smoothing", p.auto_smoothing);
  p.section_degree = table.get("section_degree", p.section_degree);
  p.joint_continuity = table.get("joint_continuity", p.joint_continuity);
  p.smooth_orientation = table.get("smooth_orientation", p.smooth_orientation);
  if (auto s = table.get_string("inflection")) {
    try {
      p.inflection = inflection_test_from_string(*s);
    } catch (const std::invalid_argument& e) {
      table.fail("inflection", std::string(e.what()).substr(std::string("inflection: ").size()));
    }
  }
  p.inflection_tolerance_deg = table.get("inflection_tolerance", p.inflection_tolerance_deg);
  p.tolerance_mm = table.get("tolerance", p.tolerance_mm);
  p.angle_tolerance_deg = table.get("angle_tolerance_deg", p.angle_tolerance_deg);
  p.world = table.get("world", p.world);
  p.breaks = table.get("breaks", p.breaks);
  p.break_sigma = table.get("break_sigma", p.break_sigma);
  p.break_jump_mm_s = table.get("break_jump", p.break_jump_mm_s);
  p.break_stop_mm_s = table.get("break_stop_speed", p.break_stop_mm_s);
  p.break_stop_s = table.get("break_stop_time", p.break_stop_s);
  // Sections were checked one by one above, at their own lines.
  if (auto e = find_problem(p)) table.fail(e->key, e->message);
  table.finish();
  return p;
}

nlohmann::json params_to_json(const Params& p) {
  nlohmann::json j;
  j["method"] = to_string(p.method);
  j["rd"] = p.rd_mm_s;
  j["rk"] = p.rk_deg;
  nlohmann::json secs = nlohmann::json::array();
  for (const Section& s : p.sections) {
    secs.push_back({{"start", s.start}, {"end", s.end}, {"degree", s.degree}});
  }
  j["sections"] = secs;
  j["section_length"] = p.section_length_s;
  j["auto_smoothing"] = p.auto_smoothing;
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
