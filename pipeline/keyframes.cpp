// SPDX-License-Identifier: MIT
#include "pipeline/keyframes.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <unordered_map>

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

// For each sample strictly between keyframes a and b, the weights al and be
// of a's leaving and b's arriving velocity in the segment's cubic Hermite,
// and r, the sample minus the part the positions give: the curve there is
// s[i].p - (r - al v_leaving - be v_arriving).
struct Term {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  double al = 0.0, be = 0.0;
};

// The sums over a segment's samples of the products of their terms that the
// least-squares refit of its end velocities reads: they depend on its ends'
// positions and times, not on their velocities.
struct Moments {
  double aa = 0.0, ab = 0.0, bb = 0.0;
  Eigen::Vector3d ra = Eigen::Vector3d::Zero(), rb = Eigen::Vector3d::Zero();
};

// The constants of the segment from a to b that its samples' terms read.
struct Ends {
  Ends(const Keyframe& a, const Keyframe& b)
      : t0(a.s.t), T(b.s.t - a.s.t), p0(a.s.p), chord(b.s.p - a.s.p) {}
  // The term of sample x.
  Term term(const Sample& x) const {
    const double u = (x.t - t0) / T, w = u - 1.0, uw = u * w;
    const double h01 = u * u * (3.0 - 2.0 * u);
    return {(x.p - p0) - h01 * chord, uw * w * T, uw * u * T};
  }
  double t0, T;
  Eigen::Vector3d p0, chord;
};

// The terms of the segment from a to b, stored at terms[i - a.index - 1]
// for each of its samples i, and their sums.
Moments segment_terms(const Samples& s, const Keyframe& a, const Keyframe& b, Term* terms) {
  // Summed in locals: the stores to `terms` may not alias them, so the sums
  // stay in registers instead of going through the returned value.
  double aa = 0.0, ab = 0.0, bb = 0.0;
  Eigen::Vector3d ra = Eigen::Vector3d::Zero(), rb = Eigen::Vector3d::Zero();
  const Ends ends(a, b);
  for (std::size_t i = a.index + 1; i < b.index; ++i) {
    const Term x = ends.term(s[i]);
    terms[i - a.index - 1] = x;
    aa += x.al * x.al;
    ab += x.al * x.be;
    bb += x.be * x.be;
    ra += x.al * x.r;
    rb += x.be * x.r;
  }
  return {aa, ab, bb, ra, rb};
}

// The squared distance of the curve from the sample with term x, with va
// leaving and vb arriving.
inline double squared_error(const Term& x, const Eigen::Vector3d& va, const Eigen::Vector3d& vb) {
  return (x.r - x.al * va - x.be * vb).squaredNorm();
}

Eigen::Vector3d& arriving(Keyframe& k) {
  return k.v_in ? *k.v_in : k.s.v;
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
  std::vector<double> scale(n, 1.0);
  std::vector<bool> sig(n, false);
  // The change between V_{i-1} and V_i is located at sample i (with eq. 1
  // velocities V_i is the chord i -> i+1, so the turn between chords
  // i-1 -> i and i -> i+1 happens at sample i).
  double na = s[0].v.norm();  // |V_{i-1}|
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector3d& a = s[i - 1].v;
    const Eigen::Vector3d& b = s[i].v;
    const double nb = b.norm();
    const double ab = na * nb;
    double scale_i = 1.0, mag = 0.0;
    if (test == InflectionTest::Turn) {
      u[i] = a.cross(b);
      scale_i = ab;
      mag = ab > 0.0 ? u[i].norm() / ab : 0.0;  // |sin(turn)|
    } else {
      u[i] = b - a;
      const double vmax = std::max(na, nb);
      scale_i = vmax;
      mag = vmax > 0.0 ? u[i].norm() / vmax : 0.0;
    }
    scale[i] = scale_i > 0.0 ? scale_i : 1.0;
    sig[i] = ab > 0.0 && mag > tol;
    na = nb;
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
  std::size_t na_of = 0;  // the sample whose velocity's length na is
  double na = s[0].v.norm();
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
    if (na_of != ref) {
      na = a.norm();
      na_of = ref;
    }
    const double nb = b.norm();
    if (na > 0.0 && nb > 0.0 && a.dot(b) / (na * nb) < cos_rk) {  // angle > R_K
      k.push_back(make(s, i, KeyframeReason::Angle));
      ref = i;
    }
  }
  if (rotated(s.size() - 1) && s.size() - 2 > ref) {
    k.push_back(make(s, s.size() - 2, KeyframeReason::Rotation));
  }
  k.push_back(make(s, s.size() - 1, KeyframeReason::Last));
  const ErrorBound bound{p.tolerance_mm, p.angle_tolerance_deg};
  refine_keyframes(s, k, bound);
  prune_keyframes(s, k, bound);
  return k;
}

void refine_keyframes(const Samples& s, Keyframes& k, double tolerance_mm) {
  refine_keyframes(s, k, ErrorBound{tolerance_mm, 0.0});
}

BoundError::BoundError(const ErrorBound& b)
    : inv_p_(b.position_mm > 0.0 ? 1.0 / b.position_mm : 0.0),
      inv_a_(b.angle_deg > 0.0 ? 180.0 / (std::numbers::pi * b.angle_deg) : 0.0) {}

double BoundError::at(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, const Sample& s,
                      double floor) const {
  const double e = (p - s.p).norm() * inv_p_;
  if (inv_a_ == 0.0) return e;
  // angle = 2 acos(|a.b|) <= pi sqrt(1 - |a.b|) for unit quaternions (the
  // small term covers their rounding).
  const double d = std::min(1.0, std::abs(q.coeffs().dot(s.q.coeffs())));
  const double most = std::numbers::pi * std::sqrt(1.0 - d + 1e-12) * inv_a_;
  if (most <= std::max(e, floor)) return e;
  return std::max(e, angle_between(q, s.q) * inv_a_);
}

double BoundError::at(const CurvePoint& c, const Sample& s, double floor) const {
  return at(c.p, c.q, s, floor);
}

void refine_keyframes(const Samples& s, Keyframes& k, const ErrorBound& bound) {
  const BoundError error(bound);
  if (!error.active() || k.size() < 2) return;
  Keyframes out;
  out.reserve(k.size());
  // Depth-first split of each segment at its worst sample.
  struct Span {
    std::size_t a, b;  // into s
  };
  std::vector<Span> stack;
  std::vector<std::size_t> added;
  std::vector<Eigen::Vector3d> p;  // the curve at the span's samples (with the angle bound)
  std::vector<Eigen::Quaterniond> q;
  const Eigen::Quaterniond none = Eigen::Quaterniond::Identity();
  for (std::size_t j = 0; j + 1 < k.size(); ++j) {
    stack.assign(1, {k[j].index, k[j + 1].index});
    added.clear();
    while (!stack.empty()) {
      const Span sp = stack.back();
      stack.pop_back();
      // The ends' own samples: k[j] and k[j + 1] are those of their indices.
      const Sample& sa = sp.a == k[j].index ? k[j].s : s[sp.a];
      const Sample& sb = sp.b == k[j + 1].index ? k[j + 1].s : s[sp.b];
      const SegmentCurve curve(sa, sb, sb.v);
      double worst = 1.0;  // each error as a fraction of its bound; over when > 1
      std::size_t at = 0;
      if (error.angular() && sp.b > sp.a + 1) {
        const std::span<const Sample> inner(s.data() + sp.a + 1, sp.b - sp.a - 1);
        p.resize(inner.size());
        q.resize(inner.size());
        curve.poses(inner, p.data(), q.data());
      }
      for (std::size_t i = sp.a + 1; i < sp.b; ++i) {
        double e;
        if (error.angular()) {
          const std::size_t r = i - sp.a - 1;
          e = error.at(p[r], q[r], s[i], worst);
        } else {
          e = error.at(curve.position(s[i].t), none, s[i], worst);
        }
        if (e > worst) {
          worst = e;
          at = i;
        }
      }
      if (at == 0) continue;
      added.push_back(at);
      stack.push_back({at, sp.b});
      stack.push_back({sp.a, at});
    }
    out.push_back(k[j]);
    std::sort(added.begin(), added.end());
    for (const std::size_t i : added) out.push_back(make(s, i, KeyframeReason::ErrorBound));
  }
  out.push_back(k.back());
  k = std::move(out);
}

void prune_keyframes(const Samples& s, Keyframes& k, const ErrorBound& bound) {
  const BoundError error(bound);
  if (!error.active() || k.size() < 3) return;
  const double rms_cap = kMergeRmsFraction * bound.position_mm;
  const bool positional = bound.position_mm > 0.0;
  const double most = bound.position_mm * bound.position_mm;
  double sq = 0.0, n = 0.0;  // squared position errors of the segments checked
  // The terms of every sample i in the segment of k it lies in, at terms[i],
  // and those of the merged segment of the keyframe being tried, from its
  // first sample on: the curve there is s[i].p - (r - al v_leaving - be
  // v_arriving).
  std::vector<Term> terms(s.size()), merged;
  std::size_t over = 0;  // the sample where within() found the merged segment over the bound
  // The last merged segment from each keyframe's sample whose positions were
  // over the bound, by its end, the first sample found over and its sums
  // (which do not depend on the velocities).
  struct Tried {
    std::size_t b = 0, over = 0;
    Moments m;
  };
  std::unordered_map<std::size_t, Tried> tried(k.size());
  // The terms of the merged segment from a to b into `merged`, and their sums.
  auto merge_terms = [&](const Keyframe& a, const Keyframe& b) {
    if (merged.size() < b.index - a.index) merged.resize(b.index - a.index);
    return segment_terms(s, a, b, merged.data());
  };
  // Every position of the merged segment from a to b within the bound.
  auto within = [&](const Keyframe& a, const Keyframe& b) {
    if (!positional) return true;
    const Eigen::Vector3d& va = a.s.v;
    const Eigen::Vector3d& vb = incoming_velocity(b);
    for (std::size_t i = a.index + 1; i < b.index; ++i) {
      const double e = squared_error(merged[i - a.index - 1], va, vb);
      if (e > most) {
        over = i;
        return false;
      }
      sq += e;
      n += 1.0;
    }
    return true;
  };
  // The same for a segment of k where only a velocity changed.
  auto positions_within = [&](const Keyframe& a, const Keyframe& b) {
    if (!positional) return true;
    const Eigen::Vector3d& va = a.s.v;
    const Eigen::Vector3d& vb = incoming_velocity(b);
    for (std::size_t i = a.index + 1; i < b.index; ++i) {
      const double d = squared_error(terms[i], va, vb);
      if (d > most) return false;
      sq += d;
      n += 1.0;
    }
    return true;
  };
  // Every orientation of the merged segment within the bound (the slerp does
  // not depend on the velocities; on the segments on either side it is the
  // one already within the bound).
  auto angles_within = [&](const Keyframe& a, const Keyframe& b) {
    if (!error.angular()) return true;
    const SegmentCurve curve(a, b);
    for (std::size_t i = a.index + 1; i < b.index; ++i) {
      if (error.at(s[i].p, curve.orientation(s[i].t), s[i], 1.0) > 1.0) return false;
    }
    return true;
  };
  auto optional = [](KeyframeReason r) {
    return r == KeyframeReason::ErrorBound || r == KeyframeReason::Inflection ||
           r == KeyframeReason::Angle;
  };
  // Each segment's sums, along k (segment k[j] -> k[j + 1]).
  std::vector<Moments> moments(k.size() - 1);
  for (std::size_t j = 0; j + 1 < k.size(); ++j)
    moments[j] = segment_terms(s, k[j], k[j + 1], terms.data() + k[j].index + 1);
  // Passes until one drops nothing (a keyframe kept for want of a refit
  // further on may go once that one has been made), at most a few. A pass
  // after the first tries only the keyframes within two of one whose
  // velocity the previous pass changed: for the others nothing the test
  // reads has changed.
  std::vector<char> changed(k.size(), 1);  // by the previous pass, along k
  for (int pass = 0; pass < 4 && k.size() > 2; ++pass) {
    std::vector<char> now(k.size(), 0);  // by this pass, along k
    Keyframes out{k.front()};
    std::vector<char> out_changed{now.front()};  // by this pass, along out
    std::vector<Moments> out_moments;            // along out
    Moments pending = moments.front();           // of the segment out.back() -> k[j]
    auto worth_trying = [&](std::size_t j) {
      for (std::size_t d = j >= 2 ? j - 2 : 0; d <= j + 2 && d < k.size(); ++d) {
        if (changed[d] || now[d]) return true;
      }
      const std::size_t m = out_changed.size();
      return out_changed[m - 1] || (m > 1 && out_changed[m - 2]);
    };
    auto keep = [&](std::size_t j) {
      out.push_back(k[j]);
      out_changed.push_back(now[j]);
      out_moments.push_back(pending);
      pending = moments[j];
    };
    for (std::size_t j = 1; j + 1 < k.size(); ++j) {
      if (!optional(k[j].reason) || !worth_trying(j)) {
        keep(j);
        continue;
      }
      // Without k[j]: a's leaving and b's arriving velocity refitted to the
      // segments they then shape (a to b, and before a and after b where the
      // velocity there is the same one, not split).
      Keyframe a = out.back(), b = k[j + 1];
      const Keyframe* before = out.size() > 1 && !a.v_in ? &out[out.size() - 2] : nullptr;
      const Keyframe* after = j + 2 < k.size() && !b.v_in ? &k[j + 2] : nullptr;
      double g00 = 0.0, g01 = 0.0, g11 = 0.0;
      Eigen::Vector3d r0 = Eigen::Vector3d::Zero(), r1 = Eigen::Vector3d::Zero();
      if (before) {
        const Moments& m = out_moments.back();
        g00 += m.bb;
        r0 += m.rb - m.ab * before->s.v;
      }
      Tried& last = tried[a.index];
      const bool again = last.b == b.index;
      const Moments mid = again ? last.m : merge_terms(a, b);
      g00 += mid.aa;
      g01 += mid.ab;
      g11 += mid.bb;
      r0 += mid.ra;
      r1 += mid.rb;
      if (after) {
        const Moments& m = moments[j + 1];
        g11 += m.aa;
        r1 += m.ra - m.ab * incoming_velocity(*after);
      }
      // A small pull towards the velocities they have keeps the 2x2 system
      // regular (g00, g11 > 0: k[j]'s own sample lies between a and b).
      const double w0 = 1e-6 * g00, w1 = 1e-6 * g11;
      r0 += w0 * a.s.v;
      r1 += w1 * incoming_velocity(b);
      g00 += w0;
      g11 += w1;
      const double det = g00 * g11 - g01 * g01;
      a.s.v = (g11 * r0 - g01 * r1) / det;
      arriving(b) = (g00 * r1 - g01 * r0) / det;
      // A merged segment tried before is most often over the bound again at
      // the sample it was over then: checked there first.
      if (again) {
        const Term x = Ends(a, b).term(s[last.over]);
        if (squared_error(x, a.s.v, incoming_velocity(b)) > most) {
          keep(j);
          continue;
        }
        merge_terms(a, b);
      }
      sq = 0.0;
      n = 0.0;
      over = 0;
      if (!a.s.v.allFinite() || !incoming_velocity(b).allFinite() || !within(a, b) ||
          (before && !positions_within(*before, a)) || (after && !positions_within(b, *after)) ||
          (rms_cap > 0.0 && sq > rms_cap * rms_cap * n) || !angles_within(a, b)) {
        if (over > 0) last = {b.index, over, mid};
        keep(j);
        continue;
      }
      out.back() = a;
      out_changed.back() = 1;
      k[j + 1] = b;
      now[j + 1] = 1;
      std::copy(merged.begin(), merged.begin() + static_cast<std::ptrdiff_t>(b.index - a.index - 1),
                terms.begin() + static_cast<std::ptrdiff_t>(a.index + 1));
      pending = mid;
    }
    out.push_back(k.back());
    out_changed.push_back(now.back());
    out_moments.push_back(pending);
    const bool dropped = out.size() < k.size();
    k = std::move(out);
    changed = std::move(out_changed);
    moments = std::move(out_moments);
    if (!dropped) break;
  }
}

}  // namespace wandrec::pipeline
