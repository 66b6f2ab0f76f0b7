// SPDX-License-Identifier: MIT
// `wandrec plot`'s SVG: the five layers of a processed take, read back from
// the files `wandrec process` writes, with one element per sample,
// keyframe and section end.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>

#include "common/input_error.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/io/report.hpp"
#include "pipeline/process.hpp"
#include "studio/plot_svg.hpp"

namespace wandrec::studio {
namespace {
namespace fs = std::filesystem;

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(PlotSvg, DrawsEveryLayerOfAProcessedTake) {
  std::string pattern = (fs::temp_directory_path() / "wandrec-plot-XXXXXX").string();
  ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
  const fs::path dir = pattern;
  // The paper's first experiment: x = 40 theta, y = 100 sin theta, 30 Hz.
  pipeline::Samples in(249);
  for (std::size_t i = 0; i < in.size(); ++i) {
    const double th = 5 * M_PI * static_cast<double>(i) / 248;
    in[i].t = static_cast<double>(i) / 30;
    in[i].p = Eigen::Vector3d(40 * th + 500, 100 * std::sin(th) - 20, 300);
  }
  pipeline::write_samples_csv(dir / "samples.csv", in);
  pipeline::Params p;
  p.rd_mm_s = 1e6;
  p.sections = {{0.0, 4.0, 7}, {4.0, 8.2, 7}};
  const pipeline::Result r = pipeline::process(pipeline::read_samples_csv(dir / "samples.csv"), p);
  pipeline::write_outputs(r, p, dir / "out");

  const PlotInput pi = read_plot_input(dir / "out", dir / "samples.csv");
  ASSERT_EQ(pi.keyframes.size(), r.keyframes.size());
  EXPECT_EQ(pi.keyframes[3].s.v, r.keyframes[3].s.v);
  EXPECT_EQ(pi.sections.size(), 2u);
  PlotCounts c;
  const std::string svg = render_svg(pi, PlotView::XY, 800, 500, &c);
  EXPECT_EQ(c.input, 249u);
  EXPECT_EQ(c.optimized, r.optimized.size());
  EXPECT_EQ(c.keyframes, r.keyframes.size());
  EXPECT_EQ(c.reproduced, r.reproduced.size());
  EXPECT_EQ(c.section_marks, 4u);
  // The elements are in the document: 249 + kept + keyframes dots, one
  // handle line per keyframe, four section rings, one polyline of the curve.
  EXPECT_EQ(count(svg, "<circle cx") - 6 /* legend */,
            249 + r.optimized.size() + r.keyframes.size() + 4);
  EXPECT_EQ(count(svg, "stroke=\"#ff9a1f\""), 2u);
  EXPECT_EQ(count(svg, "<polyline"), 1u);
  // Input drawn relative to the origin: the first input point and the first
  // curve point coincide on the figure.
  const std::regex first_dot("<g fill=\"#9a9a9a\">\\n<circle cx=\"([0-9.]+)\" cy=\"([0-9.]+)\"");
  const std::regex curve("points=\"([0-9.]+),([0-9.]+) ");
  std::smatch a, b;
  ASSERT_TRUE(std::regex_search(svg, a, first_dot));
  ASSERT_TRUE(std::regex_search(svg, b, curve));
  EXPECT_NEAR(std::stod(a[1]), std::stod(b[1]), 3.0);
  EXPECT_NEAR(std::stod(a[2]), std::stod(b[2]), 3.0);
  EXPECT_THROW(plot_view_from_string("top"), std::invalid_argument);
  EXPECT_THROW(read_plot_input(dir, dir / "samples.csv"), std::runtime_error);  // no report.json
  // A keyframe CSV with a sample index that is not one: file:line:column.
  {
    std::ofstream(dir / "out" / "keyframes.csv")
        << "t,x,y,z,vx_out,vy_out,vz_out,index,vx_in,vy_in,vz_in\n0,1,2,3,0,0,0,0,0,0,0\n"
           "1,1,2,3,0,0,0,1.5,0,0,0\n";
  }
  try {
    read_plot_input(dir / "out", dir / "samples.csv");
    ADD_FAILURE() << "a fractional keyframe index was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "out" / "keyframes.csv").string() +
                                         ":3:15: column 'index': expected a sample index, got 1.5");
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace wandrec::studio
