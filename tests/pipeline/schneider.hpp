// SPDX-License-Identifier: MIT
#pragma once
// Yardstick for the keyframe count: a corner-preserving curve fitter after
// P. J. Schneider, "An algorithm for automatically fitting digitized
// curves", Graphics Gems (1990). Between two corners the points are fitted
// by one cubic Bezier whose end tangent directions are fixed and whose two
// tangent lengths are the least-squares solution; when the largest error is
// over the bound the fit is repeated after Newton-Raphson
// reparameterisation (up to 4 times, while the error is within 4x the
// bound), and otherwise split at the worst point, the two halves sharing a
// tangent direction there. Corners are never smoothed over: each side has
// its own tangent.
//
// Two parameterisations:
//  - Geometric (Schneider's own): chord-length start values refined by
//    Newton; the error is the distance to the curve, timing is lost (a
//    player could not replay it at the recorded speed).
//  - Time: u = (t - t0) / (t1 - t0), no reparameterisation; the error is the
//    distance at the sample's time, the pipeline's own error measure.
#include <Eigen/Core>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline::test {

enum class Parameterisation { Geometric, Time };

struct BezierPiece {
  std::size_t first = 0, last = 0;  // sample indices of its ends
  Eigen::Vector3d c[4];
};

class SchneiderFitter {
 public:
  SchneiderFitter(std::span<const Sample> s, double max_error, Parameterisation mode)
      : s_(s), bound_(max_error), mode_(mode) {}

  // Fits between consecutive corners (sorted sample indices, ends included
  // automatically). Returns the pieces in order.
  std::vector<BezierPiece> fit(std::vector<std::size_t> corners) {
    pieces_.clear();
    corners.insert(corners.begin(), 0);
    corners.push_back(s_.size() - 1);
    for (std::size_t j = 0; j + 1 < corners.size(); ++j) {
      const std::size_t a = corners[j], b = corners[j + 1];
      if (b <= a) continue;
      fit_cubic(a, b, left_tangent(a, b), right_tangent(a, b));
    }
    return pieces_;
  }

  // Largest error of the fitted pieces over all samples (mm), measured as
  // the fitter measures it.
  double max_error() const { return max_seen_; }

 private:
  Eigen::Vector3d pt(std::size_t i) const { return s_[i].p; }

  // End tangents from the neighbouring points, as Schneider does, but over
  // a few samples so noise left by smoothing does not tilt them.
  Eigen::Vector3d left_tangent(std::size_t a, std::size_t b) const {
    const std::size_t k = std::min<std::size_t>(a + 2, b);
    return safe_unit(pt(k) - pt(a));
  }
  Eigen::Vector3d right_tangent(std::size_t a, std::size_t b) const {
    const std::size_t k = b >= a + 2 ? b - 2 : a;
    return safe_unit(pt(k) - pt(b));
  }
  Eigen::Vector3d center_tangent(std::size_t i) const { return safe_unit(pt(i - 1) - pt(i + 1)); }
  static Eigen::Vector3d safe_unit(const Eigen::Vector3d& v) {
    const double n = v.norm();
    return n > 0 ? Eigen::Vector3d(v / n) : Eigen::Vector3d::UnitX();
  }

  static Eigen::Vector3d bez(const Eigen::Vector3d* c, double u) {
    const double a = 1 - u;
    return a * a * a * c[0] + 3 * a * a * u * c[1] + 3 * a * u * u * c[2] + u * u * u * c[3];
  }

  std::vector<double> initial_u(std::size_t a, std::size_t b) const {
    std::vector<double> u(b - a + 1, 0.0);
    if (mode_ == Parameterisation::Time) {
      for (std::size_t i = a; i <= b; ++i) u[i - a] = (s_[i].t - s_[a].t) / (s_[b].t - s_[a].t);
      return u;
    }
    for (std::size_t i = a + 1; i <= b; ++i) u[i - a] = u[i - a - 1] + (pt(i) - pt(i - 1)).norm();
    const double total = u.back();
    for (double& x : u) x = total > 0 ? x / total : 0.0;
    return u;
  }

  // Least-squares tangent lengths with fixed directions (Schneider's
  // GenerateBezier), with his fallback to a third of the chord.
  void generate(std::size_t a, std::size_t b, const std::vector<double>& u,
                const Eigen::Vector3d& t1, const Eigen::Vector3d& t2, Eigen::Vector3d* c) const {
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    Eigen::Vector2d X = Eigen::Vector2d::Zero();
    const Eigen::Vector3d p0 = pt(a), p3 = pt(b);
    for (std::size_t i = a; i <= b; ++i) {
      const double x = u[i - a], y = 1 - x;
      const Eigen::Vector3d A1 = t1 * (3 * x * y * y), A2 = t2 * (3 * x * x * y);
      C(0, 0) += A1.dot(A1);
      C(0, 1) += A1.dot(A2);
      C(1, 1) += A2.dot(A2);
      const Eigen::Vector3d tmp =
          pt(i) - (p0 * (y * y * y + 3 * x * y * y) + p3 * (x * x * x + 3 * x * x * y));
      X(0) += A1.dot(tmp);
      X(1) += A2.dot(tmp);
    }
    C(1, 0) = C(0, 1);
    const double det = C.determinant();
    double al = 0, ar = 0;
    if (std::abs(det) > 1e-12 * (C(0, 0) * C(1, 1) + 1e-300)) {
      const Eigen::Vector2d al_ar = C.inverse() * X;
      al = al_ar(0);
      ar = al_ar(1);
    }
    const double seg = (p3 - p0).norm();
    const double eps = 1e-6 * seg;
    if (al < eps || ar < eps) al = ar = seg / 3.0;
    c[0] = p0;
    c[1] = p0 + t1 * al;
    c[2] = p3 + t2 * ar;
    c[3] = p3;
  }

  double max_err(std::size_t a, std::size_t b, const std::vector<double>& u,
                 const Eigen::Vector3d* c, std::size_t& split) const {
    double worst = 0;
    split = (a + b) / 2;
    for (std::size_t i = a + 1; i < b; ++i) {
      const double e = (bez(c, u[i - a]) - pt(i)).norm();
      if (e >= worst) {
        worst = e;
        split = i;
      }
    }
    return worst;
  }

  void reparameterise(std::size_t a, std::size_t b, std::vector<double>& u,
                      const Eigen::Vector3d* c) const {
    Eigen::Vector3d d1[3], d2[2];
    for (int k = 0; k < 3; ++k) d1[k] = 3 * (c[k + 1] - c[k]);
    for (int k = 0; k < 2; ++k) d2[k] = 2 * (d1[k + 1] - d1[k]);
    for (std::size_t i = a; i <= b; ++i) {
      const double x = u[i - a], y = 1 - x;
      const Eigen::Vector3d q = bez(c, x);
      const Eigen::Vector3d q1 = y * y * d1[0] + 2 * x * y * d1[1] + x * x * d1[2];
      const Eigen::Vector3d q2 = y * d2[0] + x * d2[1];
      const double num = (q - pt(i)).dot(q1);
      const double den = q1.dot(q1) + (q - pt(i)).dot(q2);
      if (std::abs(den) > 1e-300) u[i - a] = std::clamp(x - num / den, 0.0, 1.0);
    }
  }

  void emit(std::size_t a, std::size_t b, const Eigen::Vector3d* c, double err) {
    BezierPiece p;
    p.first = a;
    p.last = b;
    for (int k = 0; k < 4; ++k) p.c[k] = c[k];
    pieces_.push_back(p);
    max_seen_ = std::max(max_seen_, err);
  }

  void fit_cubic(std::size_t a, std::size_t b, const Eigen::Vector3d& t1,
                 const Eigen::Vector3d& t2) {
    Eigen::Vector3d c[4];
    std::vector<double> u = initial_u(a, b);
    if (b - a == 1) {
      const double d = (pt(b) - pt(a)).norm() / 3.0;
      c[0] = pt(a);
      c[1] = pt(a) + t1 * d;
      c[2] = pt(b) + t2 * d;
      c[3] = pt(b);
      emit(a, b, c, 0.0);
      return;
    }
    generate(a, b, u, t1, t2, c);
    std::size_t split = 0;
    double err = max_err(a, b, u, c, split);
    if (err <= bound_) {
      emit(a, b, c, err);
      return;
    }
    if (mode_ == Parameterisation::Geometric && err < 4 * bound_) {
      for (int it = 0; it < 4; ++it) {
        reparameterise(a, b, u, c);
        generate(a, b, u, t1, t2, c);
        err = max_err(a, b, u, c, split);
        if (err <= bound_) {
          emit(a, b, c, err);
          return;
        }
      }
    }
    split = std::clamp(split, a + 1, b - 1);
    const Eigen::Vector3d tc = center_tangent(split);
    fit_cubic(a, split, t1, tc);
    fit_cubic(split, b, -tc, t2);
  }

  std::span<const Sample> s_;
  double bound_;
  Parameterisation mode_;
  std::vector<BezierPiece> pieces_;
  double max_seen_ = 0;
};

// Keyframes of a fit: the piece ends (first sample, every joint, last sample).
inline std::size_t keyframe_count(const std::vector<BezierPiece>& pieces) {
  return pieces.empty() ? 0 : pieces.size() + 1;
}

}  // namespace wandrec::pipeline::test
