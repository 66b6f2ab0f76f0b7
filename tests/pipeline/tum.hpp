// SPDX-License-Identifier: MIT
#pragma once
// The TUM RGB-D trajectories of shared/data/tum for the pipeline tests:
// where they are, their conversion to our CSV, the ground truth between its
// samples, and the absolute trajectory error (ATE) after a rigid fit.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/number_format.hpp"
#include "pipeline/metrics.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::pipeline::test {

// shared/ sits beside the clone (CI and the development tree alike); a
// worktree elsewhere names it by WANDREC_SHARED_DIR. Empty when absent.
inline std::filesystem::path tum_dir() {
  namespace fs = std::filesystem;
  std::vector<fs::path> where;
  if (const char* env = std::getenv("WANDREC_SHARED_DIR")) where.push_back(fs::path(env));
  where.push_back(fs::path(WANDREC_SOURCE_DIR) / ".." / "shared");
  for (const fs::path& p : where) {
    if (fs::exists(p / "data" / "tum" / "freiburg1_xyz-rgbdslam.txt")) return p / "data" / "tum";
  }
  return {};
}

// TUM "timestamp tx ty tz qx qy qz qw" (m) -> our CSV (mm, quaternion w
// first). A pose whose stamp repeats the one before (freiburg2_desk's
// ground truth has one) is left out and counted in `repeated`.
inline std::string tum_to_csv(const std::filesystem::path& path, int* repeated = nullptr) {
  std::ifstream in(path);
  std::string line, out = "t,x,y,z,qw,qx,qy,qz\n";
  double last = -1.0;
  if (repeated) *repeated = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(ss >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) continue;
    if (t <= last) {
      if (repeated) ++*repeated;
      continue;
    }
    last = t;
    for (double v : {t, x * 1000, y * 1000, z * 1000, qw, qx, qy}) {
      out += wandrec::format_double(v) + ",";
    }
    out += wandrec::format_double(qz) + "\n";
  }
  return out;
}

// The ground truth samples around time t and where t lies between them
// (nullopt when outside or across a gap of more than 50 ms).
struct Between {
  const Sample* a;
  const Sample* b;
  double u;
};
inline std::optional<Between> between(const Samples& gt, double t) {
  auto it =
      std::lower_bound(gt.begin(), gt.end(), t, [](const Sample& s, double v) { return s.t < v; });
  if (it == gt.begin() || it == gt.end()) return std::nullopt;
  const Sample& b = *it;
  const Sample& a = *(it - 1);
  if (b.t - a.t > 0.05) return std::nullopt;
  return Between{&a, &b, (t - a.t) / (b.t - a.t)};
}

// Ground truth position at time t by linear interpolation.
inline std::optional<Eigen::Vector3d> truth_at(const Samples& gt, double t) {
  const auto w = between(gt, t);
  if (!w) return std::nullopt;
  return w->a->p + w->u * (w->b->p - w->a->p);
}

// The same for the orientation (slerp).
inline std::optional<Eigen::Quaterniond> truth_orientation_at(const Samples& gt, double t) {
  const auto w = between(gt, t);
  if (!w) return std::nullopt;
  return w->a->q.slerp(w->u, w->b->q);
}

// ATE: RMS (and max) distance after the least-squares rigid fit of est to gt.
inline double ate(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt,
                  double* max_out) {
  const Eigen::Isometry3d T = rigid_fit(est, gt);
  std::vector<Eigen::Vector3d> aligned;
  for (const auto& p : est) aligned.push_back(T * p);
  const ErrorStats e = point_error(aligned, gt);
  if (max_out) *max_out = e.max;
  return e.rms;
}

}  // namespace wandrec::pipeline::test
