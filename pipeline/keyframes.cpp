// SPDX-License-Identifier: MIT
#include "pipeline/keyframes.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "pipeline/bezier.hpp"
#include "pipeline/orientation.hpp"

namespace wandrec::pipeline {
namespace {

Keyframe make(const Samples& s, std::size_t i, KeyframeReason r) {
  return {s[i], i, r, std::nullopt};
}

// Sign-flip detection over vectors u_i located at sample i (i = 1..n-2),
// significant when sig[i]. The reference is the direction of u at the last
// flip (or the first significant u), not the previous sample: near a planar
// inflection with a little out-of-plane wobble the turn vector swings round
// gradually, so neighbours never point apart although the turn has reversed.
std::vector<std::size_t> flips(const std::vector<Eigen::Vector3d>& u,
                               const std::vector<double>& scale, const std::vector<bool>& sig,
                               std::size_t n) {
  std::vector<std::size_t> out;
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  std::size_t last = 0;  // last significant sample on the reference's side; 0 = none
  auto proj = [&](std::size_t i) { return std::abs(u[i].dot(ref)) / scale[i]; };
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (!sig[i]) continue;
    if (last == 0) {
      ref = u[i].normalized();
      last = i;
      continue;
    }
    if (u[i].dot(ref) >= 0.0) {
      last = i;
      continue;
    }
    std::size_t k;
    if (i - last > 1) {
      k = (last + i) / 2;  // middle of the near-zero run between them
      if ((last + i) % 2 == 1 && scale[k + 1] > 0 && proj(k + 1) < proj(k)) ++k;
    } else {
      k = proj(i) < proj(last) ? i : last;
    }
    if (out.empty() || out.back() != k) out.push_back(k);
    ref = u[i].normalized();
    last = i;
  }
  return out;
}

}  // namespace

std::vector<std::size_t> find_inflections(const Samples& s, InflectionTest test,
                                          double tolerance_deg) {
  const std::size_t n = s.size();
  std::vector<std::size_t> out;
  if (n < 3) return out;
  if (test == InflectionTest::Literal) {
    for (std::size_t i = 1; i + 1 < n; ++i) {
      if (s[i - 1].v.dot(s[i].v) * s[i].v.dot(s[i + 1].v) < 0.0) out.push_back(i);
    }
    return out;
  }
  const double tol = std::sin(tolerance_deg * std::numbers::pi / 180.0);
  std::vector<Eigen::Vector3d> u(n, Eigen::Vector3d::Zero());
  std::vector<double> mag(n, 0.0), scale(n, 1.0);
  std::vector<bool> sig(n, false);
  // The change between V_{i-1} and V_i is located at sample i (with eq. 1
  // velocities V_i is the chord i -> i+1, so the turn between chords
  // i-1 -> i and i -> i+1 happens at sample i).
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector3d& a = s[i - 1].v;
    const Eigen::Vector3d& b = s[i].v;
    const double ab = a.norm() * b.norm();
    double scale_i = 1.0;
    if (test == InflectionTest::Turn) {
      u[i] = a.cross(b);
      scale_i = ab;
      mag[i] = ab > 0.0 ? u[i].norm() / ab : 0.0;  // |sin(turn)|
    } else {
      u[i] = b - a;
      const double vmax = std::max(a.norm(), b.norm());
      scale_i = vmax;
      mag[i] = vmax > 0.0 ? u[i].norm() / vmax : 0.0;
    }
    scale[i] = scale_i > 0.0 ? scale_i : 1.0;
    sig[i] = ab > 0.0 && mag[i] > tol;
  }
  return flips(u, scale, sig, n);
}

Keyframes extract_keyframes(const Samples& s, const Params& p) {
  Keyframes k;
  if (s.empty()) return k;
  k.push_back(make(s, 0, KeyframeReason::First));
  if (s.size() == 1) return k;
  const std::vector<std::size_t> infl =
      find_inflections(s, p.inflection, p.inflection_tolerance_deg);
  const double cos_rk = std::cos(p.rk_deg * std::numbers::pi / 180.0);
  const RotationLimit max_rotation(kMaxKeyframeRotationDeg * std::numbers::pi / 180.0);
  std::size_t next_infl = 0;
  std::size_t ref = 0;
  auto rotated = [&](std::size_t i) { return max_rotation.exceeded(s[ref].q, s[i].q); };
  for (std::size_t i = 1; i + 1 < s.size(); ++i) {
    if (rotated(i) && i - 1 > ref) {
      k.push_back(make(s, i - 1, KeyframeReason::Rotation));
      ref = i - 1;
    }
    while (next_infl < infl.size() && infl[next_infl] < i) ++next_infl;
    if (next_infl < infl.size() && infl[next_infl] == i) {
      k.push_back(make(s, i, KeyframeReason::Inflection));
      ref = i;
      continue;
    }
    if (rotated(i)) {  // one step of more than the limit
      k.push_back(make(s, i, KeyframeReason::Rotation));
      ref = i;
      continue;
    }
    const Eigen::Vector3d& a = s[ref].v;
    const Eigen::Vector3d& b = s[i].v;
    const double na = a.norm(), nb = b.norm();
    if (na > 0.0 && nb > 0.0 && a.dot(b) / (na * nb) < cos_rk) {  // angle > R_K
      k.push_back(make(s, i, KeyframeReason::Angle));
      ref = i;
    }
  }
  if (rotated(s.size() - 1) && s.size() - 2 > ref) {
    k.push_back(make(s, s.size() - 2, KeyframeReason::Rotation));
  }
  k.push_back(make(s, s.size() - 1, KeyframeReason::Last));
  refine_keyframes(s, k, ErrorBound{p.tolerance_mm, p.angle_tolerance_deg});
  return k;
}

void refine_keyframes(const Samples& s, Keyframes& k, double tolerance_mm) {
  refine_keyframes(s, k, ErrorBound{tolerance_mm, 0.0});
}

BoundError::BoundError(const ErrorBound& b)
    : inv_p_(b.position_mm > 0.0 ? 1.0 / b.position_mm : 0.0),
      inv_a_(b.angle_deg > 0.0 ? 180.0 / (std::numbers::pi * b.angle_deg) : 0.0) {}

double BoundError::at(const CurvePoint& c, const Sample& s, double floor) const {
  const double e = (c.p - s.p).norm() * inv_p_;
  if (inv_a_ == 0.0) return e;
  // angle = 2 acos(|a.b|) <= pi sqrt(1 - |a.b|) for unit quaternions (the
  // small term covers their rounding).
  const double d = std::min(1.0, std::abs(c.q.coeffs().dot(s.q.coeffs())));
  const double most = std::numbers::pi * std::sqrt(1.0 - d + 1e-12) * inv_a_;
  if (most <= std::max(e, floor)) return e;
  return std::max(e, angle_between(c.q, s.q) * inv_a_);
}

void refine_keyframes(const Samples& s, Keyframes& k, const ErrorBound& bound) {
  const BoundError error(bound);
  if (!error.active() || k.size() < 2) return;
  Keyframes out;
  out.reserve(k.size());
  // Depth-first split of each segment at its worst sample.
  struct Span {
    Keyframe a, b;
  };
  for (std::size_t j = 0; j + 1 < k.size(); ++j) {
    std::vector<Span> stack{{k[j], k[j + 1]}};
    std::vector<Keyframe> added;
    while (!stack.empty()) {
      const Span sp = stack.back();
      stack.pop_back();
      const SegmentCurve curve(sp.a.s, sp.b.s, sp.b.s.v);
      double worst = 1.0;  // each error as a fraction of its bound; over when > 1
      std::size_t at = 0;
      for (std::size_t i = sp.a.index + 1; i < sp.b.index; ++i) {
        const double e = error.at(curve.at(s[i].t), s[i], worst);
        if (e > worst) {
          worst = e;
          at = i;
        }
      }
      if (at == 0) continue;
      const Keyframe mid = make(s, at, KeyframeReason::ErrorBound);
      added.push_back(mid);
      stack.push_back({mid, sp.b});
      stack.push_back({sp.a, mid});
    }
    out.push_back(k[j]);
    std::sort(added.begin(), added.end(),
              [](const Keyframe& x, const Keyframe& y) { return x.index < y.index; });
    out.insert(out.end(), added.begin(), added.end());
  }
  out.push_back(k.back());
  k = std::move(out);
}

}  // namespace wandrec::pipeline
