// SPDX-License-Identifier: MIT
// The figures of the paper's experiments in docs/pipeline.md: each input as
// tests/pipeline/test_experiments.cpp makes it, processed by `wandrec
// process` and drawn by `wandrec plot`; the plot's layer counts must equal
// the report's. The SVGs are left in <build>/tests/studio/figures/.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>

#include "pipeline/io/csv.hpp"
#include "tests/pipeline/synth.hpp"
#include "tests/support/programs.hpp"

namespace wandrec::studio {
namespace {
namespace fs = std::filesystem;
using std::numbers::pi;

struct Figure {
  std::string name;
  pipeline::Samples input;
  std::string options;  // for `wandrec process`
};

std::vector<Figure> experiments() {
  std::vector<Figure> f;
  {  // exp. 1: x = 40 theta, y = 100 sin theta, 249 points at 30 Hz
    const double w = 5 * pi / 248 * 30.0;
    f.push_back(
        {"experiment-1",
         pipeline::test::sample_curve(
             [&](double t) { return Eigen::Vector3d(40 * w * t, 100 * std::sin(w * t), 0); }, 249,
             1.0 / 30),
         "--rd 1000000"});
  }
  {  // exp. 2: circle r 115 mm, 7 rev/min, noise 2 mm, 8 outliers
    const double omega = 7 * 2 * pi / 60;
    pipeline::Samples in = pipeline::test::sample_curve(
        [&](double t) {
          return Eigen::Vector3d(115 * std::cos(omega * t), 115 * std::sin(omega * t), 0);
        },
        323, 1.0 / 30);
    pipeline::test::add_noise(in, 2.0, 2024);
    std::mt19937 rng(99);
    std::uniform_real_distribution<double> mag(60, 120);
    for (std::size_t i = 17; i < 323; i += 39) {
      Eigen::Vector3d d(mag(rng), mag(rng) - 90, mag(rng) - 90);
      in[i].p += mag(rng) * d.normalized();
    }
    f.push_back(
        {"experiment-2", in,
         "--rd 600 --section-length " + std::to_string(in.back().t / 8) + " --section-degree 3"});
  }
  {  // exp. 3 (A): crescent, noise 1 mm, one section 0:2.9 of degree 15
    const double T = 85 / 30.0;
    pipeline::Samples in = pipeline::test::sample_curve(
        [&](double t) {
          const double s = 2 * pi * t / T;
          const double rad = 100 + 25 * std::sin(s), phi = 1.2 * std::cos(s);
          return Eigen::Vector3d(rad * std::cos(phi), rad * std::sin(phi), 0);
        },
        86, 1.0 / 30);
    pipeline::test::add_noise(in, 1.0, 86);
    f.push_back({"experiment-3", in, "--rd 1000 --section 0:2.9:15"});
  }
  return f;
}

TEST(PlotFigures, PaperExperimentsDrawnWithTheReportsCounts) {
  const fs::path dir = fs::path(WANDREC_BINARY_DIR) / "tests/studio/figures";
  fs::create_directories(dir);
  for (const Figure& f : experiments()) {
    const fs::path out = dir / f.name;
    pipeline::write_samples_csv(dir / (f.name + ".csv"), f.input);
    const auto p = test::run_command(test::program_command("tools/wandrec") + " process --in " +
                                     test::shell_quote((dir / (f.name + ".csv")).string()) +
                                     " --out " + test::shell_quote(out.string()) + " " + f.options);
    ASSERT_EQ(p.status, 0) << p.out;
    const auto svg = dir / (f.name + ".svg");
    const auto r = test::run_command(
        test::program_command("tools/wandrec") + " plot " + test::shell_quote(out.string()) +
        " --in " + test::shell_quote((dir / (f.name + ".csv")).string()) + " --out " +
        test::shell_quote(svg.string()) + " --title " + f.name + " --width 640 --height 420");
    ASSERT_EQ(r.status, 0) << r.out;
    std::ifstream rf(out / "report.json");
    const nlohmann::json report = nlohmann::json::parse(rf);
    const std::string want =
        std::to_string(report["input_points"].get<std::size_t>()) + " input points, " +
        std::to_string(2 * report["sections_fitted"].size()) + " section marks, " +
        std::to_string(report["kept_points"].get<std::size_t>()) + " optimised points, " +
        std::to_string(report["keyframes"].get<std::size_t>()) + " keyframes, " +
        std::to_string(report["input_points"].get<std::size_t>()) + " curve points";
    EXPECT_NE(r.out.find(want), std::string::npos) << r.out << "\nwant: " << want;
    EXPECT_TRUE(fs::file_size(svg) > 1000) << svg;
  }
}

}  // namespace
}  // namespace wandrec::studio
