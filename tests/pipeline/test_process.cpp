// SPDX-License-Identifier: MIT
// The whole chain: origin handling, outputs and report keys, errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>

#include "common/number_format.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/io/report.hpp"
#include "pipeline/noise.hpp"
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

TEST(Process, MetricsAreTheCurveErrorsAtTheKeptSamples) {
  // With samples dropped as outliers, relative and world: the reported
  // errors are exactly curve_error of the keyframes against the optimised
  // samples and against the kept raw ones (in output coordinates).
  Samples in = helix();
  in[50].p += Eigen::Vector3d(80, 0, 0);
  in[120].p += Eigen::Vector3d(0, -90, 30);
  for (bool world : {false, true}) {
    Params p;
    p.rd_mm_s = 1000;
    p.world = world;
    const Result r = process(in, p);
    ASSERT_FALSE(r.outlier_indices.empty());
    Samples kept;
    for (std::size_t i = 0; i < r.input.size(); ++i) {
      if (std::find(r.outlier_indices.begin(), r.outlier_indices.end(), i) !=
          r.outlier_indices.end())
        continue;
      kept.push_back(r.input[i]);
      if (r.relative) kept.back().p -= r.origin;
    }
    const CurveError o = curve_error(r.keyframes, r.optimized);
    const CurveError k = curve_error(r.keyframes, kept);
    for (const auto& [got, want] :
         {std::pair{r.metrics.vs_optimized, o}, {r.metrics.vs_input, k}}) {
      EXPECT_EQ(got.position_mm.rms, want.position_mm.rms) << world;
      EXPECT_EQ(got.position_mm.max, want.position_mm.max) << world;
      EXPECT_EQ(got.position_mm.count, want.position_mm.count) << world;
      EXPECT_EQ(got.orientation_deg.rms, want.orientation_deg.rms) << world;
      EXPECT_EQ(got.orientation_deg.max, want.orientation_deg.max) << world;
      EXPECT_EQ(got.orientation_deg.count, want.orientation_deg.count) << world;
    }
    EXPECT_EQ(r.metrics.vs_input.position_mm.count, in.size() - r.outlier_indices.size());
  }
}

TEST(Process, BadInputIsAnErrorNotACrash) {
  Params p;
  EXPECT_THROW(process(Samples{}, p), std::invalid_argument);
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
  Params p = paper_params();  // R_D 50 mm/s against a 120 mm/s helix
  const Result r = process(helix(), p);
  EXPECT_GT(r.outlier_indices.size(), 100u);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("rd"), std::string::npos);
}

TEST(Process, KeyframeTimesAreTheSamplesOwnDecimals) {
  // A helix stamped from an epoch clock at 30 Hz to the microsecond.
  std::string text = "t,x,y,z\n";
  std::vector<std::string> since_start;  // each sample's time since the first, as text
  for (int k = 0; k < 200; ++k) {
    const long long us = 33333LL * k;
    const std::string frac = std::to_string(us % 1000000);
    const std::string pad = std::string(6 - frac.size(), '0') + frac;
    const Eigen::Vector3d p = helix()[static_cast<std::size_t>(k)].p;
    text += std::to_string(1700000000LL + us / 1000000) + "." + pad + "," +
            wandrec::format_double(p.x()) + "," + wandrec::format_double(p.y()) + "," +
            wandrec::format_double(p.z()) + "\n";
    std::string rel = std::to_string(us / 1000000) + "." + pad;
    while (rel.back() == '0') rel.pop_back();
    if (rel.back() == '.') rel.pop_back();
    since_start.push_back(rel);
  }
  Params p;
  p.rd_mm_s = 1000;
  p.tolerance_mm = 0.5;
  const Result r = process(parse_recording_csv(text, "epoch.csv"), p);
  EXPECT_EQ(r.start_time_s, 1700000000.0);
  ASSERT_GT(r.keyframes.size(), 4u);
  for (const Keyframe& k : r.keyframes) {
    EXPECT_EQ(wandrec::format_double(k.s.t), since_start[k.index]) << k.index;
  }
  // Samples with doubles for times: subtracted in whole nanoseconds.
  Samples in = helix();
  for (std::size_t i = 0; i < in.size(); ++i) in[i].t = 1.0 + 0.033333 * static_cast<double>(i);
  const Result d = process(in, p);
  EXPECT_EQ(wandrec::format_double(d.input[8].t), "0.266664");
  EXPECT_EQ(d.start_time_s, 1.0);
}

TEST(Process, SectionLengthUnderTwoSamplePeriodsIsAnError) {
  Params p;
  p.rd_mm_s = 1000;
  p.section_length_s = 0.05;  // the helix is sampled at 30 Hz: 2 periods are 0.0667 s
  try {
    process(helix(), p);
    FAIL() << "no error";
  } catch (const ParamError& e) {
    EXPECT_EQ(e.key, "section_length");
    EXPECT_EQ(e.message, "must span at least 2 sample periods of this take (0.0667 s; got 0.05 s)");
  }
  p.section_length_s = 0.07;
  EXPECT_NO_THROW(process(helix(), p));
}

TEST(Process, NoiseEstimateFromThirdDifferences) {
  const auto path = [](double t) {
    return Eigen::Vector3d(300 * std::cos(t), 200 * std::sin(1.3 * t), 50 * t);
  };
  Samples s = test::sample_curve(path, 3000, 1.0 / 60);
  EXPECT_LT(estimate_noise_mm(s), 0.005);  // the motion alone leaves almost nothing
  test::add_noise(s, 0.5, 7);
  EXPECT_NEAR(estimate_noise_mm(s), 0.5, 0.04);
  for (std::size_t i = 100; i < s.size(); i += 600) s[i].p.x() += 300;  // jumps
  EXPECT_NEAR(estimate_noise_mm(s), 0.5, 0.05);
  EXPECT_EQ(estimate_noise_mm(Samples(3)), 0.0);
}

TEST(Process, ASectionTooStiffForItsMotionWarns) {
  Samples in = helix();
  test::add_noise(in, 0.2, 3);
  Params p;
  p.rd_mm_s = 1000;
  p.sections = {{0.0, 6.6, 0}};  // a constant over a 6.6 s helix
  Result r = process(in, p);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].rfind("section 0:6.6:0 stays ", 0), 0u) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("its degree is too low for its length"), std::string::npos);
  p.sections = {{0.0, 3.3, 9}, {3.3, 6.6, 9}};
  r = process(in, p);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
}

// The studio reruns only the keyframe stage when R_K, the inflection test
// or the bounds change: the smoothed stage of one set of parameters,
// finished with another that smooths alike, is process() with the other.
TEST(Process, FinishingAStageWithFewerOptimisedSamplesMeasuresThoseItHas) {
  // A stage not made by smooth_take (its optimised samples cut short): the
  // errors are taken at the optimised samples there are, never past them.
  SmoothedTake st = smooth_take(helix(), Params{});
  ASSERT_TRUE(st.result.outlier_indices.empty());
  st.result.optimized.resize(st.result.optimized.size() - 10);
  const Result r = finish_take(st, Params{});
  EXPECT_EQ(r.metrics.vs_optimized.position_mm.count, st.result.optimized.size());
  EXPECT_EQ(r.metrics.vs_input.position_mm.count, st.result.optimized.size());
  EXPECT_EQ(r.reproduced.size(), st.result.input.size());
}

TEST(Process, FinishingASmoothedTakeWithOtherKeyframeParametersIsProcess) {
  Samples in = helix();
  test::add_noise(in, 0.3, 7);
  Params a;
  Params b = a;
  b.rk_deg = 20;
  b.inflection = InflectionTest::VelocityChange;
  b.tolerance_mm = 0.2;
  b.angle_tolerance_deg = 0.2;
  ASSERT_TRUE(same_smoothing(a, b));
  const SmoothedTake st = smooth_take(in, a);
  EXPECT_TRUE(st.result.keyframes.empty());
  const Result from_a = finish_take(st, a);
  const Result from_b = finish_take(st, b);
  const Result direct = process(in, b);
  EXPECT_EQ(from_a.keyframes.size(), process(in, a).keyframes.size());
  EXPECT_NE(from_b.keyframes.size(), from_a.keyframes.size());
  ASSERT_EQ(from_b.keyframes.size(), direct.keyframes.size());
  for (std::size_t i = 0; i < direct.keyframes.size(); ++i) {
    EXPECT_EQ(from_b.keyframes[i].s.t, direct.keyframes[i].s.t) << i;
    EXPECT_EQ(from_b.keyframes[i].s.p, direct.keyframes[i].s.p) << i;
    EXPECT_EQ(from_b.keyframes[i].s.v, direct.keyframes[i].s.v) << i;
  }
  EXPECT_EQ(from_b.metrics.vs_input.position_mm.rms, direct.metrics.vs_input.position_mm.rms);
  EXPECT_EQ(from_b.metrics.vs_optimized.orientation_deg.max,
            direct.metrics.vs_optimized.orientation_deg.max);
  EXPECT_EQ(from_b.reproduced.size(), in.size());

  // Every other parameter changes the smoothing stage.
  const std::vector<std::function<void(Params&)>> changes = {
      [](Params& p) { p.method = Method::Paper; },
      [](Params& p) { p.rd_mm_s = 1000; },
      [](Params& p) {
        p.sections = {Section{0, 3, 5}};
      },
      [](Params& p) { p.section_length_s = 1.0; },
      [](Params& p) { p.auto_smoothing = false; },
      [](Params& p) { p.section_degree = 3; },
      [](Params& p) { p.joint_continuity = 1; },
      [](Params& p) { p.smooth_orientation = false; },
      [](Params& p) { p.world = true; },
      [](Params& p) { p.breaks = false; },
      [](Params& p) { p.break_sigma = 5; },
      [](Params& p) { p.break_jump_mm_s = 50; },
      [](Params& p) { p.break_stop_mm_s = 10; },
      [](Params& p) { p.break_stop_s = 0.2; },
  };
  for (std::size_t i = 0; i < changes.size(); ++i) {
    Params c = b;
    changes[i](c);
    EXPECT_FALSE(same_smoothing(a, c)) << "change " << i;
  }
}
