// SPDX-License-Identifier: MIT
// Keyframe count against a corner-preserving Schneider fitter (schneider.hpp)
// at the same error bound, on the bounce, hand-drawn square and circle of
// break_cases.hpp. docs/pipeline.md quotes the printed table.
#include <gtest/gtest.h>

#include <cstdio>
#include <numbers>

#include "break_cases.hpp"
#include "pipeline/process.hpp"
#include "schneider.hpp"

using namespace wandrec::pipeline;

namespace {

struct Row {
  std::size_t pipeline = 0, time = 0, geometric = 0;
  double pipeline_max = 0, time_max = 0, geometric_max = 0;
};

Row compare(const test::BreakCase& c, double bound) {
  Params p;
  p.rd_mm_s = 1e6;
  p.section_length_s = 0.5;
  p.tolerance_mm = bound;
  const Result r = process(c.samples(), p);
  std::vector<std::size_t> corners;
  for (const Break& b : r.breaks) corners.push_back(b.index);
  Row row;
  row.pipeline = r.keyframes.size();
  row.pipeline_max = r.metrics.vs_optimized.position_mm.max;
  test::SchneiderFitter ft(r.optimized, bound, test::Parameterisation::Time);
  row.time = test::keyframe_count(ft.fit(corners));
  row.time_max = ft.max_error();
  test::SchneiderFitter fg(r.optimized, bound, test::Parameterisation::Geometric);
  row.geometric = test::keyframe_count(fg.fit(corners));
  row.geometric_max = fg.max_error();
  std::printf(
      "[yardstick] %-7s bound %.2f mm: pipeline %3zu keyframes (max %.3f mm), "
      "Schneider by time %3zu (max %.3f), geometric %3zu (max %.3f), ratio %.2f\n",
      c.name.c_str(), bound, row.pipeline, row.pipeline_max, row.time, row.time_max, row.geometric,
      row.geometric_max, static_cast<double>(row.pipeline) / static_cast<double>(row.time));
  return row;
}

}  // namespace

TEST(Yardstick, FitterMeetsItsBoundAndKeepsCorners) {
  // An L with a sharp corner: by time the fitter needs the corner as a
  // piece end, and then one piece per leg is exact.
  Samples s;
  for (int i = 0; i <= 40; ++i) {
    Sample x;
    x.t = i / 40.0;
    x.p = i <= 20 ? Eigen::Vector3d(5.0 * i, 0, 0) : Eigen::Vector3d(100, 5.0 * (i - 20), 0);
    s.push_back(x);
  }
  test::SchneiderFitter f(s, 0.01, test::Parameterisation::Time);
  const auto pieces = f.fit({20});
  EXPECT_EQ(pieces.size(), 2u);
  EXPECT_LE(f.max_error(), 0.01);
  // Without the corner it must split more than once to meet the bound.
  test::SchneiderFitter g(s, 0.01, test::Parameterisation::Time);
  EXPECT_GT(g.fit({}).size(), 2u);
  EXPECT_LE(g.max_error(), 0.01);
}

TEST(Yardstick, FewerThanOneAndAFifthTheYardstickKeyframes) {
  for (const test::BreakCase& c : {test::bouncing_ball(), test::hand_square(), test::circle()}) {
    for (double bound : {0.5, 0.25}) {
      const Row r = compare(c, bound);
      EXPECT_LE(r.pipeline_max, bound) << c.name;
      EXPECT_LE(r.time_max, bound) << c.name;
      EXPECT_LE(r.geometric_max, bound) << c.name;
      EXPECT_LE(static_cast<double>(r.pipeline), 1.2 * static_cast<double>(r.time))
          << c.name << " bound " << bound;
    }
  }
}
