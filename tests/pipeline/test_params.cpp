// SPDX-License-Identifier: MIT
// Parameters: TOML [pipeline] table, sections syntax, validation, JSON form.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/io/params_io.hpp"
#include "pipeline/params.hpp"
#include "tests/support/config_errors.hpp"

using namespace wandrec::pipeline;
using namespace std::string_view_literals;

namespace {
Params from_text(const std::string& text) {
  const toml::table root = wandrec::parse_toml_text(text, "cfg.toml");
  wandrec::TomlReader top(root, "cfg.toml");
  auto t = top.table("pipeline");
  if (!t) return {};
  return params_from_toml(*t);
}
std::string error_of(const std::string& text) {
  return wandrec::test::config_error_of([&] { from_text(text); });
}
}  // namespace

TEST(Params, PaperMethodHasThePapersThresholds) {
  const Params p = paper_params();
  EXPECT_EQ(p.method, Method::Paper);
  EXPECT_EQ(p.rd_mm_s, 50.0);
  EXPECT_EQ(p.rk_deg, 90.0);
  EXPECT_TRUE(p.sections.empty());
  EXPECT_EQ(p.inflection, InflectionTest::Turn);
  EXPECT_EQ(p.tolerance_mm, 0.0);
  EXPECT_EQ(p.angle_tolerance_deg, 0.0);
  EXPECT_FALSE(p.world);
}

TEST(Params, DefaultMethodBoundsTheErrorAndAllowsAHandsSpeed) {
  const Params p;
  EXPECT_EQ(p.method, Method::Auto);
  EXPECT_EQ(p.rd_mm_s, 3000.0);
  EXPECT_EQ(p.tolerance_mm, 0.5);
  EXPECT_EQ(p.angle_tolerance_deg, 0.5);
  EXPECT_EQ(p.rk_deg, 90.0);
  EXPECT_EQ(defaults_for(Method::Auto).tolerance_mm, 0.5);
}

TEST(Params, MethodKeySetsTheDefaultsOfTheOtherKeys) {
  const Params paper = from_text("[pipeline]\nmethod = \"paper\"\ntolerance = 1\n");
  EXPECT_EQ(paper.method, Method::Paper);
  EXPECT_EQ(paper.rd_mm_s, 50.0);
  EXPECT_EQ(paper.tolerance_mm, 1.0);  // a key given wins over the method's default
  EXPECT_EQ(paper.angle_tolerance_deg, 0.0);
  const Params deflt = from_text("[pipeline]\nrk = 45\n");
  EXPECT_EQ(deflt.method, Method::Auto);
  EXPECT_EQ(deflt.tolerance_mm, 0.5);
  // A --method given on the command line overrides the file's method.
  const toml::table root = wandrec::parse_toml_text("[pipeline]\nmethod = \"paper\"\n", "cfg.toml");
  wandrec::TomlReader top(root, "cfg.toml");
  auto t = top.table("pipeline");
  ASSERT_TRUE(t);
  const Params over = params_from_toml(*t, Method::Auto);
  EXPECT_EQ(over.method, Method::Auto);
  EXPECT_EQ(over.rd_mm_s, 3000.0);
  EXPECT_EQ(error_of("[pipeline]\nmethod = \"fast\"\n"),
            "cfg.toml:2:10: pipeline.method: expected \"auto\" or \"paper\", got \"fast\"");
  EXPECT_EQ(method_from_string("paper"), Method::Paper);
  EXPECT_STREQ(to_string(Method::Auto), "auto");
}

TEST(Params, ReadsEveryKey) {
  const Params p = from_text(R"(
[pipeline]
rd = 400
rk = 45.5
sections = ["0:2.9:15", { start = 3.0, end = 5.0, degree = 10 }]
section_length = 2.0
section_degree = 7
joint_continuity = 1
smooth_orientation = false
inflection = "literal"
inflection_tolerance = 0.5
tolerance = 1.5
world = true
)");
  EXPECT_EQ(p.rd_mm_s, 400.0);
  EXPECT_EQ(p.rk_deg, 45.5);
  ASSERT_EQ(p.sections.size(), 2u);
  EXPECT_EQ(p.sections[0].end, 2.9);
  EXPECT_EQ(p.sections[0].degree, 15);
  EXPECT_EQ(p.sections[1].start, 3.0);
  EXPECT_EQ(p.sections[1].degree, 10);
  EXPECT_EQ(p.section_length_s, 2.0);
  EXPECT_EQ(p.section_degree, 7);
  EXPECT_EQ(p.joint_continuity, 1);
  EXPECT_FALSE(p.smooth_orientation);
  EXPECT_EQ(p.inflection, InflectionTest::Literal);
  EXPECT_EQ(p.inflection_tolerance_deg, 0.5);
  EXPECT_EQ(p.tolerance_mm, 1.5);
  EXPECT_TRUE(p.world);
}

TEST(Params, ErrorsNamePositionAndKey) {
  EXPECT_EQ(error_of("[pipeline]\nrd = -3\n"),
            "cfg.toml:2:6: pipeline.rd: must be a finite number > 0 mm/s (got -3)");
  EXPECT_EQ(error_of("[pipeline]\nrk = \"x\"\n"),
            "cfg.toml:2:6: pipeline.rk: expected a number, got a string");
  EXPECT_NE(error_of("[pipeline]\nrdd = 3\n").find("pipeline.rdd"), std::string::npos);
  EXPECT_EQ(error_of("[pipeline]\nsections = [\"1:0:3\"]\n"),
            "cfg.toml:2:13: pipeline.sections[0]: section '1:0:3': end must be greater than start");
  EXPECT_EQ(error_of("[pipeline]\nsections = [{ start = 0, end = 1 }]\n"),
            "cfg.toml:2:13: pipeline.sections[0]: missing key 'degree'");
  EXPECT_NE(error_of("[pipeline]\nsections = [{ start = 0, end = 1, degree = 3, x = 1 }]\n")
                .find("pipeline.sections[0].x"),
            std::string::npos);
  EXPECT_NE(error_of("[pipeline]\ninflection = \"sideways\"\n")
                .find("cfg.toml:2:14: pipeline.inflection"),
            std::string::npos);
  EXPECT_NE(error_of("[pipeline]\nsection_degree = 41\n").find("pipeline.section_degree"),
            std::string::npos);
}

TEST(Params, BreakKeys) {
  const Params p = from_text(
      "[pipeline]\nbreaks = false\nbreak_sigma = 5\nbreak_jump = 250\n"
      "break_stop_speed = 0\nbreak_stop_time = 0.3\n");
  EXPECT_FALSE(p.breaks);
  EXPECT_EQ(p.break_sigma, 5.0);
  EXPECT_EQ(p.break_jump_mm_s, 250.0);
  EXPECT_EQ(p.break_stop_mm_s, 0.0);
  EXPECT_EQ(p.break_stop_s, 0.3);
  EXPECT_TRUE(Params{}.breaks);
  EXPECT_EQ(
      error_of("[pipeline]\nbreak_sigma = 0\n"),
      "cfg.toml:2:15: pipeline.break_sigma: must be a finite number > 0 standard errors (got 0)");
  EXPECT_NE(error_of("[pipeline]\nbreak_jump = -1\n").find("cfg.toml:2:14: pipeline.break_jump"),
            std::string::npos);
  EXPECT_NE(error_of("[pipeline]\nbreak_stop_time = 0\n").find("pipeline.break_stop_time"),
            std::string::npos);
  EXPECT_NE(error_of("[pipeline]\nbreaks = 1\n").find("pipeline.breaks"), std::string::npos);
  Params q;
  q.break_stop_mm_s = std::nan("");
  EXPECT_THROW(validate(q), std::invalid_argument);
}

TEST(Params, NonFiniteAndTinyValuesAreRejectedByName) {
  EXPECT_EQ(error_of("[pipeline]\nrd = nan\n"),
            "cfg.toml:2:6: pipeline.rd: must be a finite number > 0 mm/s (got nan)");
  EXPECT_EQ(error_of("[pipeline]\nrd = inf\n"),
            "cfg.toml:2:6: pipeline.rd: must be a finite number > 0 mm/s (got inf)");
  EXPECT_EQ(
      error_of("[pipeline]\ntolerance = inf\n"),
      "cfg.toml:2:13: pipeline.tolerance: must be a finite number >= 0 mm, 0 = off (got inf)");
  EXPECT_EQ(error_of("[pipeline]\nsection_length = 1e-9\n"),
            "cfg.toml:2:18: pipeline.section_length: must be 0 (automatic, see auto_smoothing) or "
            "a length of at least "
            "0.002 s (got 1e-09)");
  EXPECT_EQ(from_text("[pipeline]\nsection_length = 0.002\n").section_length_s, 0.002);
  Params p;
  p.rk_deg = NAN;
  const std::optional<ParamError> e = find_problem(p);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->key, "rk");
  EXPECT_EQ(e->message, "must be in (0, 180] degrees (got nan)");
  p = Params{};
  p.section_length_s = -INFINITY;
  EXPECT_EQ(find_problem(p)->key, "section_length");
  EXPECT_FALSE(find_problem(Params{}));
}

TEST(Params, SectionSyntax) {
  const Section s = parse_section("0.0:2.9:15");
  EXPECT_EQ(s.start, 0.0);
  EXPECT_EQ(s.end, 2.9);
  EXPECT_EQ(s.degree, 15);
  EXPECT_THROW(parse_section("0:2.9"), std::invalid_argument);
  EXPECT_THROW(parse_section("0:2.9:1.5"), std::invalid_argument);
  EXPECT_THROW(parse_section("a:2.9:3"), std::invalid_argument);
  EXPECT_THROW(parse_section("0:2:3:4"), std::invalid_argument);
  EXPECT_THROW(parse_section("0:2:41"), std::invalid_argument);
}

TEST(Params, ValidateNamesTheKey) {
  Params p;
  p.rk_deg = 0;
  try {
    validate(p);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("rk:", 0), 0u) << e.what();
  }
}

TEST(Params, JsonHoldsEveryKeyAndReadsBack) {
  Params p = paper_params();
  p.sections = {{0.5, 1.5, 4}};
  p.tolerance_mm = 2.0;
  const nlohmann::json j = params_to_json(p);
  for (const char* k :
       {"method", "rd", "rk", "sections", "section_length", "auto_smoothing", "section_degree",
        "joint_continuity", "smooth_orientation", "inflection", "inflection_tolerance", "tolerance",
        "angle_tolerance_deg", "world", "breaks", "break_sigma", "break_jump", "break_stop_speed",
        "break_stop_time"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  // The JSON form is also valid TOML content for the same keys.
  std::string toml = "[pipeline]\n";
  for (auto& [k, v] : j.items()) toml += k + " = " + v.dump() + "\n";
  for (auto& c : toml)
    if (c == ':') c = '=';
  const Params back = from_text(toml);
  EXPECT_EQ(back.method, Method::Paper);
  EXPECT_EQ(back.rd_mm_s, 50.0);
  EXPECT_FALSE(back.auto_smoothing);
  EXPECT_EQ(back.angle_tolerance_deg, 0.0);
  EXPECT_EQ(back.tolerance_mm, 2.0);
  ASSERT_EQ(back.sections.size(), 1u);
  EXPECT_EQ(back.sections[0].degree, 4);
}
