// SPDX-License-Identifier: MIT
// Real data: the TUM RGB-D freiburg1_xyz recording (shared/data/tum), a
// hand-held motion estimated by RGB-D SLAM (noisy, ~30 Hz, dropped frames)
// and measured by motion capture (100 Hz ground truth). The estimate is
// converted to our CSV (m -> mm), run through the pipeline, and both the
// raw estimate and the reproduction are compared with the ground truth
// after a least-squares rigid fit (absolute trajectory error, ATE).
// Prints the table quoted in docs/pipeline.md.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "common/number_format.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/metrics.hpp"
#include "pipeline/process.hpp"
#include "tests/support/skip.hpp"

using namespace wandrec::pipeline;
namespace fs = std::filesystem;

namespace {

fs::path tum_dir() {
  // shared/ sits beside the clone (CI and the development tree alike).
  for (const fs::path& p : {fs::path(WANDREC_SOURCE_DIR) / ".." / "shared" / "data" / "tum"}) {
    if (fs::exists(p / "freiburg1_xyz-rgbdslam.txt")) return p;
  }
  return {};
}

// TUM "timestamp tx ty tz qx qy qz qw" (m) -> our CSV (mm, quaternion w first).
std::string tum_to_csv(const fs::path& path) {
  std::ifstream in(path);
  std::string line, out = "t,x,y,z,qw,qx,qy,qz\n";
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(ss >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) continue;
    for (double v : {t, x * 1000, y * 1000, z * 1000, qw, qx, qy}) {
      out += wandrec::format_double(v) + ",";
    }
    out += wandrec::format_double(qz) + "\n";
  }
  return out;
}

// Ground truth position at time t by linear interpolation (nullopt when
// outside or across a gap of more than 50 ms).
std::optional<Eigen::Vector3d> truth_at(const Samples& gt, double t) {
  auto it =
      std::lower_bound(gt.begin(), gt.end(), t, [](const Sample& s, double v) { return s.t < v; });
  if (it == gt.begin() || it == gt.end()) return std::nullopt;
  const Sample& b = *it;
  const Sample& a = *(it - 1);
  if (b.t - a.t > 0.05) return std::nullopt;
  const double u = (t - a.t) / (b.t - a.t);
  return a.p + u * (b.p - a.p);
}

double ate(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt,
           double* max_out) {
  const Eigen::Isometry3d T = rigid_fit(est, gt);
  std::vector<Eigen::Vector3d> aligned;
  for (const auto& p : est) aligned.push_back(T * p);
  const ErrorStats e = point_error(aligned, gt);
  if (max_out) *max_out = e.max;
  return e.rms;
}

}  // namespace

// Several settings side by side (the table of docs/pipeline.md). Only the
// error bound is asserted here: with a tolerance every optimised sample is
// within it. Which settings help is data-dependent and is reported, not asserted.
TEST(Tum, SettingsTable) {
  const fs::path dir = tum_dir();
  if (dir.empty()) {
    WANDREC_SKIP_UNLESS_CI(std::string("TUM data not found at ") + WANDREC_SOURCE_DIR +
                           "/../shared/data/tum");
  }
  const Samples est = parse_samples_csv(tum_to_csv(dir / "freiburg1_xyz-rgbdslam.txt"), "est");
  const Samples gt = parse_samples_csv(tum_to_csv(dir / "freiburg1_xyz-groundtruth.txt"), "gt");
  struct Setting {
    double length;
    int degree;
    double tolerance;
  };
  std::cout << "[tum] | section length s | degree | tolerance mm | keyframes | ATE raw mm | ATE "
               "reproduction mm | curve vs optimised rms mm |\n";
  for (const Setting c :
       {Setting{0, 0, 0}, Setting{0.5, 3, 0}, Setting{0.5, 5, 0}, Setting{1, 3, 0},
        Setting{1, 5, 0}, Setting{2, 5, 0}, Setting{2, 7, 0}, Setting{1, 5, 1}, Setting{2, 7, 1}}) {
    Params p;
    p.rd_mm_s = 2000;
    p.section_length_s = c.length;
    p.section_degree = c.degree;
    p.tolerance_mm = c.tolerance;
    const Result r = process(est, p);
    std::vector<Eigen::Vector3d> raw, rep, truth;
    for (std::size_t i = 0; i < est.size(); ++i) {
      if (auto g = truth_at(gt, est[i].t)) {
        raw.push_back(est[i].p);
        rep.push_back(r.reproduced[i].p + r.origin);
        truth.push_back(*g);
      }
    }
    std::cout << "[tum] | " << c.length << " | " << c.degree << " | " << c.tolerance << " | "
              << r.keyframes.size() << " | " << ate(raw, truth, nullptr) << " | "
              << ate(rep, truth, nullptr) << " | " << r.metrics.vs_optimized.position_mm.rms
              << " |\n";
    if (c.tolerance > 0) {
      EXPECT_LE(r.metrics.vs_optimized.position_mm.max, c.tolerance);
    }
  }
}

TEST(Tum, ReproductionIsNotWorseThanTheRawEstimate) {
  const fs::path dir = tum_dir();
  if (dir.empty()) {
    WANDREC_SKIP_UNLESS_CI(std::string("TUM data not found at ") + WANDREC_SOURCE_DIR +
                           "/../shared/data/tum");
  }
  const fs::path csv = fs::path(WANDREC_BINARY_DIR) / "tests" / "tum_fr1_xyz_rgbdslam.csv";
  fs::create_directories(csv.parent_path());
  { std::ofstream(csv) << tum_to_csv(dir / "freiburg1_xyz-rgbdslam.txt"); }
  const Samples est = read_samples_csv(csv);
  const Samples gt = parse_samples_csv(tum_to_csv(dir / "freiburg1_xyz-groundtruth.txt"), "gt");
  ASSERT_EQ(est.size(), 788u);  // every pose of the file

  Params p;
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
  // Not worse than the input, on the RMS the trajectory tools report.
  EXPECT_LE(ate_rep, ate_raw);
  EXPECT_LE(ate_opt, ate_raw);
  // And a real reduction: fewer than one keyframe in five samples.
  EXPECT_LT(r.keyframes.size() * 5, r.optimized.size());
}
