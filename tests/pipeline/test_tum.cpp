// SPDX-License-Identifier: MIT
// Real data: the TUM RGB-D freiburg1_xyz recording (shared/data/tum), a
// hand-held motion estimated by RGB-D SLAM (noisy, ~30 Hz, dropped frames)
// and measured by motion capture (100 Hz ground truth). The estimate is
// converted to our CSV (m -> mm), run through the pipeline, and both the
// raw estimate and the reproduction are compared with the ground truth
// after a least-squares rigid fit (absolute trajectory error, ATE).
// Prints the tables quoted in docs/pipeline.md and asserts what the method
// guarantees for every row (see the comments of each test).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "common/number_format.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/metrics.hpp"
#include "pipeline/noise.hpp"
#include "pipeline/process.hpp"
#include "tests/support/skip.hpp"
#include "tum.hpp"

using namespace wandrec::pipeline;
namespace fs = std::filesystem;

namespace {

using test::ate;
using test::truth_at;
using test::tum_dir;
using test::tum_to_csv;

// What one setting gives on the TUM estimate, each trajectory compared
// with the ground truth at the estimate's times (pairs within a 50 ms gap).
struct Row {
  std::size_t keyframes = 0, outliers = 0, pairs = 0, kept = 0;
  double ate_raw = 0, ate_opt = 0, ate_rep = 0;
  double curve_rms = 0, curve_max = 0;  // curve vs optimised samples (report.json)
};

Row run_setting(const Samples& est, const Samples& gt, const Params& p) {
  const Result r = process(est, p);
  Row row;
  row.keyframes = r.keyframes.size();
  row.outliers = r.metrics.outliers_removed;
  row.kept = r.optimized.size();
  row.curve_rms = r.metrics.vs_optimized.position_mm.rms;
  row.curve_max = r.metrics.vs_optimized.position_mm.max;
  std::vector<Eigen::Vector3d> raw, opt, rep, truth;
  for (std::size_t i = 0; i < est.size(); ++i) {
    const auto g = truth_at(gt, est[i].t);
    if (!g) continue;
    raw.push_back(est[i].p);
    rep.push_back(r.reproduced[i].p + r.origin);
    // Without outliers the optimised samples are the input's, one to one.
    if (r.optimized.size() == est.size()) opt.push_back(r.optimized[i].p + r.origin);
    truth.push_back(*g);
  }
  row.pairs = truth.size();
  row.ate_raw = ate(raw, truth, nullptr);
  row.ate_rep = ate(rep, truth, nullptr);
  row.ate_opt = opt.empty() ? 0.0 : ate(opt, truth, nullptr);
  return row;
}

// Of the estimate's error, the part that is white noise from frame to frame
// (third differences, pipeline/noise.hpp; sigma per axis). A least-squares
// section of degree d over n samples keeps (d + 1) / n of white noise, so
// smoothing must lower the squared ATE by about 3 sigma^2 (1 - (d + 1) / n);
// the margin asked is half of that, as the noise need not be quite white.
double white_noise_margin_mm2(double sigma_mm, int degree, double samples_per_section) {
  return 0.5 * 3.0 * sigma_mm * sigma_mm * (1.0 - (degree + 1) / samples_per_section);
}

}  // namespace

// Several settings side by side (the table of docs/pipeline.md). Which
// settings help is data dependent and is reported; asserted in every row is
// what the method guarantees whatever the data:
//  - no outliers on this recording (the docs' pairs are the same in every row);
//  - the reproduction's ATE differs from the optimised path's by at most the
//    curve's RMS distance from it (triangle inequality through the rigid
//    fit; the rms over the compared pairs is at most the reported rms times
//    sqrt(samples / pairs));
//  - without sections (and without velocity breaks, which would smooth the
//    pieces between them) the optimised path is the estimate: equal ATE;
//  - with a tolerance every optimised sample is within it, and the error
//    bound only adds keyframes: more than the same sections without a
//    tolerance, whose curve strays further than the tolerance.
TEST(Tum, SettingsTable) {
  const fs::path dir = tum_dir();
  if (dir.empty()) {
    WANDREC_SKIP_UNLESS_CI(std::string("TUM data not found at ") + WANDREC_SOURCE_DIR +
                           "/../shared/data/tum (or $WANDREC_SHARED_DIR/data/tum)");
  }
  const Samples est = parse_samples_csv(tum_to_csv(dir / "freiburg1_xyz-rgbdslam.txt"), "est");
  const Samples gt = parse_samples_csv(tum_to_csv(dir / "freiburg1_xyz-groundtruth.txt"), "gt");
  struct Setting {
    double length;
    int degree;
    double tolerance;
  };
  std::cout << "[tum] | section length s | degree | tolerance mm | keyframes | ATE raw mm | ATE "
               "optimised mm | ATE reproduction mm | curve vs optimised rms mm | max mm |\n";
  std::vector<std::pair<Setting, Row>> rows;
  for (const Setting c :
       {Setting{0, 0, 0}, Setting{0.5, 3, 0}, Setting{0.5, 5, 0}, Setting{1, 3, 0},
        Setting{1, 5, 0}, Setting{2, 5, 0}, Setting{2, 7, 0}, Setting{1, 5, 1}, Setting{2, 7, 1}}) {
    SCOPED_TRACE("section " + std::to_string(c.length) + " s, degree " + std::to_string(c.degree) +
                 ", tolerance " + std::to_string(c.tolerance));
    Params p = paper_params();
    p.rd_mm_s = 2000;
    p.section_length_s = c.length;
    p.section_degree = c.degree;
    p.tolerance_mm = c.tolerance;
    p.breaks = c.length > 0;  // without sections and breaks nothing is smoothed
    const Row row = run_setting(est, gt, p);
    std::cout << "[tum] | " << c.length << " | " << c.degree << " | " << c.tolerance << " | "
              << row.keyframes << " | " << row.ate_raw << " | " << row.ate_opt << " | "
              << row.ate_rep << " | " << row.curve_rms << " | " << row.curve_max << " |\n";
    ASSERT_EQ(row.outliers, 0u);
    ASSERT_EQ(row.kept, est.size());
    const double pair_rms_bound =
        row.curve_rms * std::sqrt(static_cast<double>(row.kept) / static_cast<double>(row.pairs));
    EXPECT_LE(std::abs(row.ate_rep - row.ate_opt), pair_rms_bound + 1e-9);
    if (c.length == 0) {
      EXPECT_NEAR(row.ate_opt, row.ate_raw, 1e-9 * row.ate_raw);
    }
    if (c.tolerance > 0) {
      EXPECT_LE(row.curve_max, c.tolerance);
      const auto same = std::find_if(rows.begin(), rows.end(), [&](const auto& r) {
        return r.first.length == c.length && r.first.degree == c.degree && r.first.tolerance == 0;
      });
      ASSERT_NE(same, rows.end());
      ASSERT_GT(same->second.curve_max, c.tolerance);
      EXPECT_LT(row.curve_rms, same->second.curve_rms / 4);
    }
    rows.emplace_back(c, row);
  }
}

// The recommended setting (1 s sections of degree 5): the optimised path and
// the reproduction are better than the raw estimate by the white-noise
// margin (white_noise_margin_mm2), and the keyframes are a real reduction.
TEST(Tum, ReproductionIsBetterThanTheRawEstimateByTheNoiseItRemoves) {
  const fs::path dir = tum_dir();
  if (dir.empty()) {
    WANDREC_SKIP_UNLESS_CI(std::string("TUM data not found at ") + WANDREC_SOURCE_DIR +
                           "/../shared/data/tum (or $WANDREC_SHARED_DIR/data/tum)");
  }
  const fs::path csv = fs::path(WANDREC_BINARY_DIR) / "tests" / "tum_fr1_xyz_rgbdslam.csv";
  fs::create_directories(csv.parent_path());
  { std::ofstream(csv) << tum_to_csv(dir / "freiburg1_xyz-rgbdslam.txt"); }
  const Samples est = read_samples_csv(csv);
  const Samples gt = parse_samples_csv(tum_to_csv(dir / "freiburg1_xyz-groundtruth.txt"), "gt");
  ASSERT_EQ(est.size(), 788u);  // every pose of the file

  Params p = paper_params();
  p.rd_mm_s = 2000;  // hand-held camera: well above its ~0.5 m/s peaks
  p.section_length_s = 1.0;
  p.section_degree = 5;
  const Result r = process(est, p);

  // Pairs (raw estimate, reproduction, optimised) with ground truth at the
  // estimate's times; the reproduction is in output coordinates + origin.
  std::vector<Eigen::Vector3d> raw, rep, opt, truth_raw, truth_opt;
  for (std::size_t i = 0; i < est.size(); ++i) {
    auto g = truth_at(gt, est[i].t);
    if (!g) continue;
    raw.push_back(est[i].p);
    rep.push_back(r.reproduced[i].p + r.origin);
    truth_raw.push_back(*g);
  }
  for (const Sample& s : r.optimized) {
    if (auto g = truth_at(gt, s.t + r.start_time_s)) {
      opt.push_back(s.p + r.origin);
      truth_opt.push_back(*g);
    }
  }
  ASSERT_GT(raw.size(), 700u);
  double max_raw, max_rep, max_opt;
  const double ate_raw = ate(raw, truth_raw, &max_raw);
  const double ate_rep = ate(rep, truth_raw, &max_rep);
  const double ate_opt = ate(opt, truth_opt, &max_opt);
  std::cout << "[tum] | trajectory | points | ATE rms mm | ATE max mm |\n"
            << "[tum] | raw estimate | " << raw.size() << " | " << ate_raw << " | " << max_raw
            << " |\n"
            << "[tum] | optimised (outliers " << r.metrics.outliers_removed << ") | " << opt.size()
            << " | " << ate_opt << " | " << max_opt << " |\n"
            << "[tum] | reproduction from " << r.keyframes.size() << " keyframes | " << rep.size()
            << " | " << ate_rep << " | " << max_rep << " |\n"
            << "[tum] curve vs optimised rms " << r.metrics.vs_optimized.position_mm.rms
            << " mm, vs input rms " << r.metrics.vs_input.position_mm.rms
            << " mm, orientation vs input rms " << r.metrics.vs_input.orientation_deg.rms
            << " deg\n";
  // Better than the input, on the RMS the trajectory tools report, by the
  // white noise that 1 s sections of degree 5 must remove.
  const double sigma = estimate_noise_mm(est);
  const double rate = static_cast<double>(est.size() - 1) / (est.back().t - est.front().t);
  const double bound = std::sqrt(ate_raw * ate_raw - white_noise_margin_mm2(sigma, 5, 1.0 * rate));
  std::cout << "[tum] white noise " << sigma << " mm per axis at " << rate
            << " samples/s: ATE must be under " << bound << " mm (raw " << ate_raw << " mm)\n";
  EXPECT_GT(sigma, 0.5);  // the margin is not vacuous
  EXPECT_LT(ate_opt, bound);
  EXPECT_LT(ate_rep, bound);
  // And a real reduction: fewer than one keyframe in five samples.
  EXPECT_LT(r.keyframes.size() * 5, r.optimized.size());
}
