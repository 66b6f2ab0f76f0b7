// SPDX-License-Identifier: MIT
#include "pipeline/orientation_smoothing.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "pipeline/orientation.hpp"
#include "pipeline/params.hpp"
#include "pipeline/smoothing.hpp"

namespace wandrec::pipeline {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// A piece is halved while a sample of its own lies further than this from its
// centre; the overlap into the neighbours (a quarter of the shorter piece)
// then stays within kChartSpanDeg.
constexpr double kSplitDeg = 2.0 * kChartSpanDeg / 3.0;
constexpr std::size_t kMinPiece = 4;

// Highest degree whose chart curve is evaluated in powers of x: up to P_5
// the monomial coefficients of a Legendre polynomial sum to at most 18.5,
// so Horner's rule stays within rounding of the Legendre sum on [-1, 1];
// they grow about as 2.4^n beyond, where the Legendre sum itself is taken.
constexpr int kMonomialDegree = 5;

struct Piece {
  std::size_t first = 0, count = 0;  // samples owned
  int degree = 0;
  bool raw = false;                                       // too fast to smooth: samples kept
  std::size_t span = 0;                                   // index of its span
  double lo = 0.0, hi = 0.0;                              // owned time range [lo, hi)
  Eigen::Quaterniond c = Eigen::Quaterniond::Identity();  // chart centre
  double mid = 0.0, half = 1.0;                           // x = (t - mid) / half
  // Coefficients of the chart curve in x, padded to four (a zero last) for
  // whole SSE pairs: of x^k if `monomial`, else of P_k.
  std::vector<Eigen::Vector4d> coef;
  bool monomial = false;

  // The fitted orientations (as recorded for a raw piece), not normalised,
  // at the n samples from `first` on, into out: the chart curve (into w),
  // its exponential and the turn by the centre each in a pass of its own,
  // so that the samples' long chains of dependent steps overlap.
  void at(const Samples& s, std::size_t first, std::size_t n, std::vector<Eigen::Vector3d>& w,
          Eigen::Quaterniond* out) const {
    if (raw) {
      for (std::size_t k = 0; k < n; ++k) out[k] = s[first + k].q;
      return;
    }
    w.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double x = (s[first + k].t - mid) / half;
      Eigen::Vector4d value;  // padded to four, as coef
      if (monomial) {
        value = coef.back();
        for (std::size_t m = coef.size() - 1; m-- > 0;) value = value * x + coef[m];
      } else {
        std::array<double, kMaxDegree + 1> basis{};
        legendre_basis(x, static_cast<int>(coef.size()) - 1, 0, basis.data());
        value = Eigen::Vector4d::Zero();
        for (std::size_t m = 0; m < coef.size(); ++m) value += basis[m] * coef[m];
      }
      w[k] = value.head<3>();
    }
    quaternion_exp(w, out);
    for (std::size_t k = 0; k < n; ++k) out[k] = c * out[k];
  }
};

// Whether a sample of [first, first + count) lies further than `limit` from
// the middle one.
bool spreads_past(const Samples& s, std::size_t first, std::size_t count,
                  const RotationLimit& limit) {
  const Eigen::Quaterniond& c = s[first + count / 2].q;
  for (std::size_t i = first; i < first + count; ++i) {
    if (limit.exceeded(c, s[i].q)) return true;
  }
  return false;
}

void split(const Samples& s, std::size_t first, std::size_t count, int degree,
           std::size_t span_count, std::size_t span, std::vector<Piece>& out) {
  static const RotationLimit split_limit(kSplitDeg * kDeg);
  static const RotationLimit raw_limit(2.0 * kSplitDeg * kDeg);
  const bool wide = spreads_past(s, first, count, split_limit);
  if (wide && count >= 2 * kMinPiece) {
    const std::size_t left = count / 2;
    split(s, first, left, degree, span_count, span, out);
    split(s, first + left, count - left, degree, span_count, span, out);
    return;
  }
  Piece p;
  p.first = first;
  p.count = count;
  p.span = span;
  p.raw = wide && spreads_past(s, first, count, raw_limit);
  // A split piece is a fraction of its section: give it the same share of the
  // section's degree (at least 2), so splitting does not loosen the fit.
  const double share = static_cast<double>(count) / static_cast<double>(span_count);
  p.degree = count == span_count
                 ? degree
                 : std::min(degree, std::max(2, static_cast<int>(std::ceil(degree * share))));
  out.push_back(std::move(p));
}

// The chart centre: the normalised sum of the piece's orientations, each
// taken with the sign nearer its middle one (the chordal mean; for samples
// within kChartSpanDeg of each other it is within a fraction of a degree of
// the geodesic mean, and any centre near them gives a faithful chart).
Eigen::Quaterniond centre(const Samples& s, std::size_t first, std::size_t count) {
  const Eigen::Vector4d ref = s[first + count / 2].q.coeffs();
  Eigen::Vector4d acc = Eigen::Vector4d::Zero();
  for (std::size_t i = first; i < first + count; ++i) {
    const Eigen::Vector4d c = s[i].q.coeffs().normalized();
    acc += c.dot(ref) < 0.0 ? Eigen::Vector4d(-c) : c;
  }
  return Eigen::Quaterniond(acc.normalized());
}

// Least-squares polynomial in the chart at the piece's centre over the
// window [wfirst, wlast).
void fit(const Samples& s, Piece& p, std::size_t wfirst, std::size_t wlast,
         OrientationSmoothing& stats) {
  const auto n = static_cast<Eigen::Index>(wlast - wfirst);
  const int d = std::min(p.degree, static_cast<int>(n) - 1);
  p.c = centre(s, p.first, p.count);
  const Eigen::Quaterniond to_chart = p.c.conjugate();
  const double t0 = s[wfirst].t, t1 = s[wlast - 1].t;
  p.mid = 0.5 * (t0 + t1);
  p.half = std::max(0.5 * (t1 - t0), 1e-12);
  std::vector<double> x(static_cast<std::size_t>(n));
  std::vector<Eigen::Quaterniond> in_chart(static_cast<std::size_t>(n));
  for (std::size_t r = 0; r < x.size(); ++r) {
    const Sample& v = s[wfirst + r];
    x[r] = (v.t - p.mid) / p.half;
    in_chart[r] = to_chart * v.q;
  }
  // The logarithms in a pass of their own: their chains overlap.
  std::vector<Eigen::Vector3d> logs(in_chart.size());
  quaternion_log(in_chart, logs.data());
  Eigen::MatrixX3d B(n, 3);
  double max_w2 = 0.0;
  for (Eigen::Index r = 0; r < n; ++r) {
    const Eigen::Vector3d& w = logs[static_cast<std::size_t>(r)];
    max_w2 = std::max(max_w2, w.squaredNorm());
    B.row(r) = w.transpose();
  }
  stats.max_chart_deg = std::max(stats.max_chart_deg, std::sqrt(max_w2) / kDeg);
  const LegendreFit f = reduce_legendre(x, B, d);
  const Eigen::MatrixXd coef = f.R.triangularView<Eigen::Upper>().solve(f.y);
  const auto m = static_cast<std::size_t>(d + 1);
  p.coef.assign(m, Eigen::Vector4d::Zero());
  p.monomial = d <= kMonomialDegree;
  if (!p.monomial) {
    for (std::size_t k = 0; k < m; ++k) {
      p.coef[k].head<3>() = coef.row(static_cast<Eigen::Index>(k)).transpose();
    }
    return;
  }
  // Powers of x: P_k's own coefficients by the same recurrence.
  std::array<double, kMaxDegree + 1> prev{}, cur{}, next{};
  cur[0] = 1.0;
  for (std::size_t k = 0; k < m; ++k) {
    const Eigen::Vector3d ck = coef.row(static_cast<Eigen::Index>(k)).transpose();
    for (std::size_t j = 0; j <= k; ++j) p.coef[j].head<3>() += cur[j] * ck;
    if (k + 1 == m) break;
    // (k+1) P_{k+1} = (2k+1) x P_k - k P_{k-1}, with legendre_basis's factors.
    const auto dk = static_cast<double>(k);
    const double up_factor = (2.0 * dk + 1.0) / (dk + 1.0), down_factor = dk / (dk + 1.0);
    for (std::size_t j = 0; j <= k + 1; ++j) {
      next[j] = (j == 0 ? 0.0 : up_factor * cur[j - 1]) - down_factor * prev[j];
    }
    prev = cur;
    cur = next;
  }
}

// Normalised linear interpolation from a (w = 0) to b (w = 1) along the
// shorter arc. The two fits blended here differ by far less than a degree,
// where it follows slerp's path to rounding at a fraction of the cost.
Eigen::Quaterniond blend(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double w) {
  const double wb = a.coeffs().dot(b.coeffs()) < 0.0 ? -w : w;
  return Eigen::Quaterniond((1.0 - w) * a.coeffs() + wb * b.coeffs()).normalized();
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * x * (x * (6.0 * x - 15.0) + 10.0);
}

void smooth_chain(Samples& s, std::span<const OrientationSpan> chain, std::size_t span0,
                  OrientationSmoothing& stats) {
  std::vector<Piece> pieces;
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const OrientationSpan& sp = chain[k];
    if (sp.count > 0) split(s, sp.first, sp.count, sp.degree, sp.count, span0 + k, pieces);
  }
  if (pieces.empty()) return;
  const std::size_t cfirst = pieces.front().first;
  const std::size_t cend = pieces.back().first + pieces.back().count;
  // Owned time ranges: joints half-way between the neighbouring samples.
  for (std::size_t j = 0; j < pieces.size(); ++j) {
    Piece& p = pieces[j];
    p.lo = j == 0 ? s[p.first].t : pieces[j - 1].hi;
    p.hi = j + 1 == pieces.size() ? s[p.first + p.count - 1].t
                                  : 0.5 * (s[p.first + p.count - 1].t + s[p.first + p.count].t);
  }
  // Overlap half-width at the joint after piece j.
  std::vector<double> h(pieces.size(), 0.0);
  for (std::size_t j = 0; j + 1 < pieces.size(); ++j) {
    h[j] = 0.25 * std::min(pieces[j].hi - pieces[j].lo, pieces[j + 1].hi - pieces[j + 1].lo);
  }
  auto index_at = [&](double t) {  // first sample of the chain with time >= t
    const auto it = std::lower_bound(s.begin() + static_cast<std::ptrdiff_t>(cfirst),
                                     s.begin() + static_cast<std::ptrdiff_t>(cend), t,
                                     [](const Sample& a, double v) { return a.t < v; });
    return static_cast<std::size_t>(it - s.begin());
  };
  for (std::size_t j = 0; j < pieces.size(); ++j) {
    Piece& p = pieces[j];
    ++stats.pieces;
    const std::size_t wfirst = j == 0 ? p.first : index_at(p.lo - h[j - 1]);
    const std::size_t wlast = j + 1 == pieces.size()
                                  ? p.first + p.count
                                  : index_at(std::nextafter(p.hi + h[j], INFINITY));
    if (p.raw) {
      stats.unsmoothed[p.span] += p.count;
    } else {
      fit(s, p, wfirst, wlast, stats);
    }
  }
  // A piece's samples, blended with the next piece's fit after p.hi - h[j]
  // and else with the previous one's before p.lo + h[j - 1]. Every fit a
  // sample of the piece needs is evaluated before any of them is written
  // (a raw piece reads the samples as recorded).
  std::vector<Eigen::Quaterniond> own, next, prev;
  std::vector<Eigen::Vector3d> curve;  // a piece's chart curve at the samples
  for (std::size_t j = 0; j < pieces.size(); ++j) {
    const Piece& p = pieces[j];
    const std::size_t end = p.first + p.count;
    std::size_t next_from = end, prev_to = p.first;
    if (j + 1 < pieces.size()) {
      while (next_from > p.first && s[next_from - 1].t > p.hi - h[j]) --next_from;
    }
    if (j > 0) {
      while (prev_to < next_from && s[prev_to].t < p.lo + h[j - 1]) ++prev_to;
    }
    own.resize(p.count);
    next.resize(end - next_from);
    prev.resize(prev_to - p.first);
    p.at(s, p.first, p.count, curve, own.data());
    if (!next.empty()) pieces[j + 1].at(s, next_from, next.size(), curve, next.data());
    if (!prev.empty()) pieces[j - 1].at(s, p.first, prev.size(), curve, prev.data());
    for (std::size_t i = p.first; i < end; ++i) {
      const double t = s[i].t;
      Eigen::Quaterniond q = own[i - p.first];
      if (i >= next_from) {
        q = blend(q, next[i - next_from], smoothstep((t - (p.hi - h[j])) / (2.0 * h[j])));
      } else if (i < prev_to) {
        const double w = smoothstep((t - (p.lo - h[j - 1])) / (2.0 * h[j - 1]));
        q = blend(prev[i - p.first], q, w);
      }
      s[i].q = q.normalized();
    }
  }
}

}  // namespace

OrientationSmoothing smooth_orientations(Samples& s, std::span<const OrientationSpan> spans) {
  OrientationSmoothing stats;
  stats.unsmoothed.assign(spans.size(), 0);
  // Chains are disjoint and each computes all its fits before writing any.
  std::size_t j = 0;
  while (j < spans.size()) {
    std::size_t e = j;
    while (e + 1 < spans.size() && spans[e].joined) ++e;
    smooth_chain(s, spans.subspan(j, e - j + 1), j, stats);
    j = e + 1;
  }
  return stats;
}

}  // namespace wandrec::pipeline
