// SPDX-License-Identifier: MIT
// The whole chain: origin handling, outputs and report keys, errors.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "pipeline/io/csv.hpp"
#include "pipeline/io/report.hpp"
#include "pipeline/process.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;
namespace fs = std::filesystem;

namespace {
Samples helix() {
  return test::sample_curve(
      [](double t) {
        return Eigen::Vector3d(500 + 60 * std::cos(2 * t), -300 + 60 * std::sin(2 * t),
                               1000 + 20 * t);
      },
      200, 1.0 / 30);
}
}  // namespace

TEST(Process, OutputsAreRelativeToTheStartUnlessWorld) {
  Samples in = helix();
  for (Sample& s : in) s.t += 1000.0;  // absolute clock
  Params p;
  p.rd_mm_s = 1000;
  p.section_length_s = 1.0;
  const Result r = process(in, p);
  EXPECT_TRUE(r.relative);
  EXPECT_EQ(r.start_time_s, 1000.0);
  EXPECT_EQ(r.input.front().t, 0.0);
  EXPECT_EQ(r.optimized.front().p, Eigen::Vector3d::Zero());
  EXPECT_EQ(r.keyframes.front().s.p, Eigen::Vector3d::Zero());
  EXPECT_LT((r.origin - in.front().p).norm(), 0.2);  // smoothed start point (fit bias)
  EXPECT_EQ(r.input.front().p, in.front().p);        // input stays as given
  p.world = true;
  const Result w = process(in, p);
  EXPECT_FALSE(w.relative);
  ASSERT_EQ(w.keyframes.size(), r.keyframes.size());
  for (std::size_t i = 0; i < w.keyframes.size(); ++i) {
    EXPECT_LT((w.keyframes[i].s.p - (r.keyframes[i].s.p + r.origin)).norm(), 1e-9);
  }
  EXPECT_NEAR(w.metrics.vs_input.position_mm.rms, r.metrics.vs_input.position_mm.rms, 1e-9);
}

TEST(Process, WritesTheFourFilesWithTheReportKeys) {
  Samples in = helix();
  in[50].p.x() += 200;  // one outlier
  Params p;
  p.rd_mm_s = 1000;
  p.sections = {{0.5, 3.0, 6}};
  const Result r = process(in, p);
  const fs::path dir = fs::path(WANDREC_BINARY_DIR) / "tests" / "pipeline_process_out";
  fs::remove_all(dir);
  write_outputs(r, p, dir);
  for (const char* f : {"optimized.csv", "keyframes.csv", "reproduced.csv", "report.json"}) {
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  }
  const Samples opt = read_samples_csv(dir / "optimized.csv");
  ASSERT_EQ(opt.size(), r.optimized.size());
  EXPECT_EQ(opt[10].p, r.optimized[10].p);  // exact numbers
  const Samples rep = read_samples_csv(dir / "reproduced.csv");
  EXPECT_EQ(rep.size(), in.size());
  EXPECT_EQ(read_samples_csv(dir / "keyframes.csv").size(), r.keyframes.size());

  std::ifstream js(dir / "report.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["input_points"], 200);
  EXPECT_EQ(j["outliers_removed"], 1);
  EXPECT_EQ(j["outlier_indices"], nlohmann::json::array({50}));
  EXPECT_EQ(j["kept_points"], 199);
  EXPECT_EQ(j["keyframes"], r.keyframes.size());
  for (const char* k : {"error_vs_optimized_mm", "error_vs_input_mm"}) {
    EXPECT_TRUE(j[k].contains("rms") && j[k].contains("max")) << k;
  }
  EXPECT_EQ(j["error_vs_input_mm"]["max"].get<double>(), r.metrics.vs_input.position_mm.max);
  EXPECT_EQ(j["parameters"]["rd"], 1000.0);
  EXPECT_EQ(j["parameters"]["rk"], 90.0);  // defaults included
  EXPECT_EQ(j["parameters"]["sections"][0]["degree"], 6);
  EXPECT_EQ(j["origin_mm"][0].get<double>(), r.origin.x());
  EXPECT_EQ(j["sections_fitted"].size(), 1u);
  fs::remove_all(dir);
}

TEST(Process, MetricsMatchADirectComputation) {
  const Samples in = helix();
  Params p;
  p.rd_mm_s = 1000;
  p.rk_deg = 30;
  const Result r = process(in, p);
  double sq = 0, mx = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const double e = (r.reproduced[i].p + r.origin - in[i].p).norm();
    sq += e * e;
    mx = std::max(mx, e);
  }
  EXPECT_NEAR(r.metrics.vs_input.position_mm.rms, std::sqrt(sq / in.size()), 1e-9);
  EXPECT_NEAR(r.metrics.vs_input.position_mm.max, mx, 1e-9);
  EXPECT_DOUBLE_EQ(r.metrics.compression_ratio, 200.0 / r.keyframes.size());
}

TEST(Process, BadInputIsAnErrorNotACrash) {
  Params p;
  EXPECT_THROW(process({}, p), std::invalid_argument);
  EXPECT_THROW(process(Samples(1), p), std::invalid_argument);
  Samples dup(3);
  dup[1].t = 1;
  dup[2].t = 1;
  EXPECT_THROW(process(dup, p), std::invalid_argument);
  p.rd_mm_s = -1;
  EXPECT_THROW(process(helix(), p), std::invalid_argument);
  Params q;
  q.rd_mm_s = 1000;
  q.sections = {{0.0, 0.1, 10}};  // 4 samples for degree 10
  EXPECT_THROW(process(helix(), q), std::invalid_argument);
}

TEST(Process, TooLowSpeedLimitWarns) {
  Params p;  // default R_D 50 mm/s against a 120 mm/s helix
  const Result r = process(helix(), p);
  EXPECT_GT(r.outlier_indices.size(), 100u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("rd"), std::string::npos);
}
