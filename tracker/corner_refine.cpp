// SPDX-License-Identifier: MIT
#include "tracker/corner_refine.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

namespace wandrec::tracker {
namespace {

// Profile across an edge, in cells of the tag: from kReach inside the black
// square to kReach outside it. The grey levels come from the outer parts
// (beyond kLevel), the step is integrated over the inner part.
constexpr double kReach = 0.6;
constexpr double kLevel = 0.35;
// A profile shorter than this (px) is too compressed by the view angle to
// place the step within it: the tag is not refined.
constexpr double kMinSpanPx = 3.0;
// Along the edge, points stop this many cells short of the corners.
constexpr double kCornerMargin = 0.6;
// Weaker steps (grey levels) are not taken as edge points.
constexpr double kMinContrast = 12.0;
// Floor of an edge's residual scatter (px): quantisation and the renderer's
// or sensor's pixel response leave at least this much.
constexpr double kMinSigmaPx = 0.02;

// Bilinear grey level at (x, y); false outside the image.
bool sample(const GrayImage& im, double x, double y, double& out) {
  if (!(x >= 0.0 && y >= 0.0 && x < im.width - 1.0 && y < im.height - 1.0)) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double fx = x - x0, fy = y - y0;
  const std::uint8_t* r0 = im.data + static_cast<std::ptrdiff_t>(y0) * im.stride + x0;
  const std::uint8_t* r1 = r0 + im.stride;
  out = (1.0 - fy) * ((1.0 - fx) * r0[0] + fx * r0[1]) + fy * ((1.0 - fx) * r1[0] + fx * r1[1]);
  return true;
}

// Pixel <-> ideal (undistorted) pixel coordinates of the camera.
struct Lens {
  const CameraModel& cam;
  bool distorted;

  Eigen::Vector2d to_pixel(const Eigen::Vector2d& ideal) const {
    if (!distorted) return ideal;
    return cam.project({(ideal.x() - cam.cx) / cam.fx, (ideal.y() - cam.cy) / cam.fy, 1.0});
  }
  Eigen::Vector2d to_ideal(const Eigen::Vector2d& px) const {
    if (!distorted) return px;
    const double xd = (px.x() - cam.cx) / cam.fx, yd = (px.y() - cam.cy) / cam.fy;
    double x = xd, y = yd;
    const auto& d = cam.dist;
    for (int it = 0; it < 20; ++it) {
      const double r2 = x * x + y * y;
      const double icdist = 1.0 / (1.0 + r2 * (d[0] + r2 * (d[1] + r2 * d[4])));
      const double dx = 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
      const double dy = d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
      x = (xd - dx) * icdist;
      y = (yd - dy) * icdist;
    }
    return {cam.fx * x + cam.cx, cam.fy * y + cam.cy};
  }
};

// Homography taking tag coordinates (cells) to ideal pixels through the
// four corner correspondences.
std::optional<Eigen::Matrix3d> homography(const std::array<Eigen::Vector2d, 4>& from,
                                          const std::array<Eigen::Vector2d, 4>& to) {
  Eigen::Matrix<double, 8, 8> A;
  Eigen::Matrix<double, 8, 1> b;
  for (int k = 0; k < 4; ++k) {
    const double x = from[static_cast<std::size_t>(k)].x(),
                 y = from[static_cast<std::size_t>(k)].y();
    const double u = to[static_cast<std::size_t>(k)].x(), v = to[static_cast<std::size_t>(k)].y();
    A.row(2 * k) << x, y, 1, 0, 0, 0, -u * x, -u * y;
    A.row(2 * k + 1) << 0, 0, 0, x, y, 1, -v * x, -v * y;
    b(2 * k) = u;
    b(2 * k + 1) = v;
  }
  Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(A);
  if (!lu.isInvertible()) return std::nullopt;
  const Eigen::Matrix<double, 8, 1> h = lu.solve(b);
  Eigen::Matrix3d H;
  H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
  return H;
}

Eigen::Vector2d apply(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(p.x(), p.y(), 1.0);
  return q.head<2>() / q.z();
}

// One located point of an edge, in ideal pixels.
bool edge_point(const GrayImage& im, const Lens& lens, Eigen::Vector2d in, Eigen::Vector2d out,
                Eigen::Vector2d& found) {
  const Eigen::Vector2d span = out - in;
  const double len = span.norm();
  if (len < kMinSpanPx) return false;  // the edge is seen too obliquely to place
  const int n = std::max(16, static_cast<int>(std::ceil(len / 0.2)));
  std::vector<double> profile(static_cast<std::size_t>(n));
  double shift_total = 0.0;
  for (int pass = 0; pass < 5; ++pass) {
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d q = lens.to_pixel(in + span * ((i + 0.5) / n));
      if (!sample(im, q.x(), q.y(), profile[static_cast<std::size_t>(i)])) return false;
    }
    // s runs from -kReach (inside) to +kReach (outside), in cells.
    double lo = 0.0, hi = 0.0, sum = 0.0;
    int nlo = 0, nhi = 0, nin = 0;
    for (int i = 0; i < n; ++i) {
      const double s = kReach * (2.0 * (i + 0.5) / n - 1.0);
      const double v = profile[static_cast<std::size_t>(i)];
      if (s < -kLevel) {
        lo += v;
        ++nlo;
      } else if (s > kLevel) {
        hi += v;
        ++nhi;
      }
    }
    if (nlo == 0 || nhi == 0) return false;
    lo /= nlo;
    hi /= nhi;
    if (!(hi - lo >= kMinContrast)) return false;
    for (int i = 0; i < n; ++i) {
      const double s = kReach * (2.0 * (i + 0.5) / n - 1.0);
      if (s < -kLevel || s > kLevel) continue;
      sum += (hi - profile[static_cast<std::size_t>(i)]) / (hi - lo);
      ++nin;
    }
    // The dark share of the inner window puts the step (in cells).
    const double step = -kLevel + 2.0 * kLevel * sum / nin;
    const double shift = step / (2.0 * kReach);  // share of the span
    in += span * shift;
    out += span * shift;
    shift_total += step;
    if (std::abs(shift_total) > kLevel) return false;  // not where the detector saw it
    if (std::abs(step) < 0.003) break;
  }
  found = 0.5 * (in + out);
  return true;
}

struct Line {
  Eigen::Vector2d c;  // centroid of the points
  Eigen::Vector2d d;  // unit direction
  Eigen::Vector2d n;  // unit normal
  double var = 0.0;   // residual variance, px^2
  double count = 0.0;
  double stt = 0.0;  // sum of squared positions along the line about c
};

// Total-least-squares line through the points, dropping those more than
// three robust standard deviations off and fitting again.
std::optional<Line> fit_line(std::vector<Eigen::Vector2d> pts) {
  Line l;
  for (int round = 0; round < 2; ++round) {
    if (pts.size() < 5) return std::nullopt;
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (const auto& p : pts) c += p;
    c /= static_cast<double>(pts.size());
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    for (const auto& p : pts) S += (p - c) * (p - c).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
    l.c = c;
    l.n = es.eigenvectors().col(0);
    l.d = es.eigenvectors().col(1);
    std::vector<double> r;
    for (const auto& p : pts) r.push_back(std::abs(l.n.dot(p - c)));
    std::vector<double> sorted = r;
    std::nth_element(sorted.begin(),
                     sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double sigma = 1.4826 * sorted[sorted.size() / 2];
    double ss = 0.0, stt = 0.0;
    for (const auto& p : pts) {
      ss += std::pow(l.n.dot(p - c), 2);
      stt += std::pow(l.d.dot(p - c), 2);
    }
    l.count = static_cast<double>(pts.size());
    l.var = ss / (l.count - 2.0);
    l.stt = stt;
    if (round == 1) break;
    std::vector<Eigen::Vector2d> kept;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      if (r[i] <= 3.0 * sigma + 0.05) kept.push_back(pts[i]);
    }
    if (kept.size() == pts.size()) break;
    pts = std::move(kept);
  }
  l.var = std::max(l.var, kMinSigmaPx * kMinSigmaPx);
  return l;
}

// One round: edges sampled along the lines the corners span.
std::optional<RefinedCorners> refine_once(const GrayImage& image, const CameraModel& camera,
                                          const std::array<std::array<double, 2>, 4>& corners,
                                          int black_cells) {
  const Lens lens{camera, camera.has_distortion()};
  const double h = black_cells / 2.0;
  static constexpr std::array<std::array<double, 2>, 4> sign{{{-1, 1}, {1, 1}, {1, -1}, {-1, -1}}};
  std::array<Eigen::Vector2d, 4> tag{}, ideal{}, detected{};
  for (std::size_t k = 0; k < 4; ++k) {
    tag[k] = {sign[k][0] * h, sign[k][1] * h};
    detected[k] = {corners[k][0], corners[k][1]};
    ideal[k] = lens.to_ideal(detected[k]);
  }
  const auto H = homography(tag, ideal);
  if (!H) return std::nullopt;

  // Edge e runs from corner e to corner e+1; its outward normal in the tag
  // is the direction of its midpoint.
  std::array<Line, 4> lines{};
  for (std::size_t e = 0; e < 4; ++e) {
    const Eigen::Vector2d a = tag[e], b = tag[(e + 1) % 4];
    const Eigen::Vector2d along = (b - a).normalized();
    const Eigen::Vector2d outward = (0.5 * (a + b)).normalized();
    const double len_px = (ideal[(e + 1) % 4] - ideal[e]).norm();
    const int n = std::clamp(static_cast<int>(len_px), 6, 400);
    std::vector<Eigen::Vector2d> pts;
    for (int j = 0; j < n; ++j) {
      const double u = kCornerMargin + (black_cells - 2.0 * kCornerMargin) * (j + 0.5) / n;
      const Eigen::Vector2d p = a + along * u;
      Eigen::Vector2d found;
      if (edge_point(image, lens, apply(*H, p - kReach * outward), apply(*H, p + kReach * outward),
                     found)) {
        pts.push_back(found);
      }
    }
    // Too few points for a line: the edge is mostly covered or blurred away.
    if (static_cast<int>(pts.size()) < std::max(5, n / 4)) return std::nullopt;
    auto l = fit_line(std::move(pts));
    if (!l) return std::nullopt;
    lines[e] = *l;
  }

  RefinedCorners out;
  const double cell_px = (ideal[2] - ideal[0]).norm() / (black_cells * std::sqrt(2.0));
  for (std::size_t k = 0; k < 4; ++k) {
    const Line& l1 = lines[(k + 3) % 4];  // the edge ending at corner k
    const Line& l2 = lines[k];            // the edge starting there
    Eigen::Matrix2d A;
    A.row(0) = l1.n.transpose();
    A.row(1) = l2.n.transpose();
    if (std::abs(A.determinant()) < 0.1) return std::nullopt;  // nearly parallel edges
    const Eigen::Vector2d x = A.inverse() * Eigen::Vector2d(l1.n.dot(l1.c), l2.n.dot(l2.c));
    auto offset_var = [&x](const Line& l) {
      const double t = l.d.dot(x - l.c);
      return l.var * (1.0 / l.count + t * t / std::max(l.stt, 1e-9));
    };
    const Eigen::Matrix2d Ai = A.inverse();
    const Eigen::Matrix2d D = Eigen::Vector2d(offset_var(l1), offset_var(l2)).asDiagonal();
    out.cov[k] = Ai * D * Ai.transpose();
    out.px[k] = lens.to_pixel(x);
    if ((out.px[k] - detected[k]).norm() > std::max(2.0, 0.5 * cell_px)) return std::nullopt;
  }
  return out;
}

}  // namespace

std::optional<RefinedCorners> refine_corners(const GrayImage& image, const CameraModel& camera,
                                             const std::array<std::array<double, 2>, 4>& corners,
                                             int black_cells) {
  if (black_cells < 2 || image.data == nullptr) return std::nullopt;
  const auto first = refine_once(image, camera, corners, black_cells);
  if (!first) return std::nullopt;
  // A second round along the refined edges: the profiles then cross each
  // edge where it is, not where the detector put it.
  std::array<std::array<double, 2>, 4> seed{};
  for (std::size_t k = 0; k < 4; ++k) seed[k] = {first->px[k].x(), first->px[k].y()};
  const auto second = refine_once(image, camera, seed, black_cells);
  if (!second) return first;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d d(corners[k][0], corners[k][1]);
    if ((second->px[k] - d).norm() > 2.5) return first;  // drifted from the detection
  }
  return second;
}

}  // namespace wandrec::tracker
