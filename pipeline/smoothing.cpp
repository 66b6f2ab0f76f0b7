// SPDX-License-Identifier: MIT
#include "pipeline/smoothing.hpp"

#include <Eigen/QR>
#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/number_format.hpp"
#include "pipeline/orientation_smoothing.hpp"
#include "pipeline/velocity.hpp"

namespace wandrec::pipeline {
namespace {

constexpr double kTouch = 1e-9;  // seconds: sections this close are joined

std::string name(const Section& s) {
  return format_double(s.start) + ":" + format_double(s.end) + ":" + std::to_string(s.degree);
}

// One section of a chain, being fitted.
struct Piece {
  Section sec;
  std::size_t first = 0, count = 0;
  double half = 1.0, mid = 0.0;  // x = (t - mid) / half
  Eigen::MatrixXd R;             // (d+1)x(d+1) upper triangular
  Eigen::MatrixXd y;             // (d+1)xC  Q^T b
  Eigen::MatrixXd coef;          // (d+1)xC
  int k_next = -1;               // constraint order to the next piece
  double x_of(double t) const { return (t - mid) / half; }
};

constexpr int kChannels = 3;  // positions only (see fit_chain)

// The least-squares problem of one section reduced by QR to R c = y.
void reduce_piece(const Samples& s, Piece& pc) {
  const int n = pc.sec.degree + 1;
  Eigen::MatrixXd A(static_cast<Eigen::Index>(pc.count), n);
  Eigen::MatrixXd B(static_cast<Eigen::Index>(pc.count), kChannels);
  std::vector<double> basis(static_cast<std::size_t>(n));
  for (std::size_t r = 0; r < pc.count; ++r) {
    const Sample& x = s[pc.first + r];
    legendre_basis(pc.x_of(x.t), pc.sec.degree, 0, basis.data());
    const auto row = static_cast<Eigen::Index>(r);
    for (int c = 0; c < n; ++c) A(row, c) = basis[static_cast<std::size_t>(c)];
    B.block(row, 0, 1, 3) = x.p.transpose();
  }
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  pc.R = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  pc.y = (qr.householderQ().transpose() * B).topRows(n);
  const double diag_min = pc.R.diagonal().cwiseAbs().minCoeff();
  const double diag_max = pc.R.diagonal().cwiseAbs().maxCoeff();
  if (!(diag_min > 1e-10 * diag_max)) {
    throw std::runtime_error("smoothing: section " + name(pc.sec) +
                             " is rank deficient (samples too clustered for degree " +
                             std::to_string(pc.sec.degree) + ")");
  }
}

// The coefficients of joined pieces: the reduced problems of every piece
// with the continuity constraints at each joint, one sparse KKT system.
void solve_joined(std::vector<Piece>& chain) {
  // Offsets of each piece's coefficients; constraint count.
  std::vector<Eigen::Index> off(chain.size());
  Eigen::Index N = 0, M = 0;
  for (std::size_t j = 0; j < chain.size(); ++j) {
    off[j] = N;
    N += chain[j].sec.degree + 1;
    if (j + 1 < chain.size()) M += chain[j].k_next + 1;
  }
  // Unknowns: [r (N) ; c (N) ; lambda (M)].
  std::vector<Eigen::Triplet<double>> trip;
  for (Eigen::Index i = 0; i < N; ++i) trip.emplace_back(i, i, 1.0);
  for (std::size_t j = 0; j < chain.size(); ++j) {
    const Piece& pc = chain[j];
    const Eigen::Index n = pc.sec.degree + 1;
    for (Eigen::Index a = 0; a < n; ++a) {
      for (Eigen::Index b = a; b < n; ++b) {
        const double v = pc.R(a, b);
        if (v == 0.0) continue;
        trip.emplace_back(off[j] + a, N + off[j] + b, v);  // R
        trip.emplace_back(N + off[j] + b, off[j] + a, v);  // R^T
      }
    }
  }
  Eigen::Index row = 2 * N;
  std::vector<double> bl, br;
  for (std::size_t j = 0; j + 1 < chain.size(); ++j) {
    const Piece& L = chain[j];
    const Piece& Rp = chain[j + 1];
    const double tau = L.sec.end;
    bl.resize(static_cast<std::size_t>(L.sec.degree + 1));
    br.resize(static_cast<std::size_t>(Rp.sec.degree + 1));
    for (int o = 0; o <= L.k_next; ++o) {
      // d^o/dt^o = (1/half)^o d^o/dx^o; rows scaled by L.half^o.
      legendre_basis(L.x_of(tau), L.sec.degree, o, bl.data());
      legendre_basis(Rp.x_of(tau), Rp.sec.degree, o, br.data());
      const double scale_r = std::pow(L.half / Rp.half, o);
      for (std::size_t a = 0; a < bl.size(); ++a) {
        const Eigen::Index col = N + off[j] + static_cast<Eigen::Index>(a);
        trip.emplace_back(row, col, bl[a]);
        trip.emplace_back(col, row, bl[a]);
      }
      for (std::size_t a = 0; a < br.size(); ++a) {
        const Eigen::Index col = N + off[j + 1] + static_cast<Eigen::Index>(a);
        trip.emplace_back(row, col, -br[a] * scale_r);
        trip.emplace_back(col, row, -br[a] * scale_r);
      }
      ++row;
    }
  }
  const Eigen::Index dim = 2 * N + M;
  Eigen::SparseMatrix<double> K(dim, dim);
  K.setFromTriplets(trip.begin(), trip.end());
  K.makeCompressed();
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(dim, kChannels);
  for (std::size_t j = 0; j < chain.size(); ++j) {
    rhs.middleRows(off[j], chain[j].sec.degree + 1) = chain[j].y;
  }
  Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> lu;
  lu.compute(K);
  if (lu.info() != Eigen::Success) {
    throw std::runtime_error("smoothing: joined sections from " + name(chain.front().sec) + " to " +
                             name(chain.back().sec) + " give a singular system");
  }
  const Eigen::MatrixXd sol = lu.solve(rhs);
  for (std::size_t j = 0; j < chain.size(); ++j) {
    chain[j].coef = sol.middleRows(N + off[j], chain[j].sec.degree + 1);
  }
}

// The fitted positions and velocities written into the samples of `pc`,
// and what the section reports.
SectionFit evaluate_piece(Samples& s, const Piece& pc) {
  const auto n = static_cast<std::size_t>(pc.sec.degree + 1);
  std::vector<double> b0(n), b1(n);
  double sq = 0.0;
  for (std::size_t r = 0; r < pc.count; ++r) {
    Sample& x = s[pc.first + r];
    const double xx = pc.x_of(x.t);
    legendre_basis(xx, pc.sec.degree, 0, b0.data());
    legendre_basis(xx, pc.sec.degree, 1, b1.data());
    Eigen::VectorXd f = Eigen::VectorXd::Zero(kChannels), df = Eigen::VectorXd::Zero(kChannels);
    for (std::size_t a = 0; a < n; ++a) {
      f += b0[a] * pc.coef.row(static_cast<Eigen::Index>(a)).transpose();
      df += b1[a] * pc.coef.row(static_cast<Eigen::Index>(a)).transpose();
    }
    const Eigen::Vector3d p = f.head<3>();
    sq += (p - x.p).squaredNorm();
    x.p = p;
    x.v = df.head<3>() / pc.half;
  }
  SectionFit fit;
  fit.section = pc.sec;
  fit.first = pc.first;
  fit.count = pc.count;
  fit.joined_to_next = pc.k_next;
  fit.rms_residual_mm = pc.count ? std::sqrt(sq / static_cast<double>(pc.count)) : 0.0;
  return fit;
}

// Positions only: orientations are fitted in local charts afterwards
// (orientation_smoothing.hpp), never in one chart for a whole chain.
void fit_chain(Samples& s, std::vector<Piece>& chain, std::vector<SectionFit>& report) {
  for (Piece& pc : chain) reduce_piece(s, pc);
  if (chain.size() == 1) {
    Piece& pc = chain.front();
    pc.coef = pc.R.triangularView<Eigen::Upper>().solve(pc.y);
  } else {
    solve_joined(chain);
  }
  for (const Piece& pc : chain) report.push_back(evaluate_piece(s, pc));
}

}  // namespace

void legendre_basis(double x, int degree, int order, double* out) {
  // D^o P_{n+1} = D^o P_{n-1} + (2n+1) D^{o-1} P_n for o >= 1, with P_{-1} = 0.
  std::vector<double> prev(static_cast<std::size_t>(degree + 1));
  std::vector<double> cur(static_cast<std::size_t>(degree + 1));
  // order 0
  cur[0] = 1.0;
  if (degree >= 1) cur[1] = x;
  for (int n = 1; n < degree; ++n) {
    const auto un = static_cast<std::size_t>(n);
    cur[un + 1] = ((2.0 * n + 1.0) * x * cur[un] - n * cur[un - 1]) / (n + 1.0);
  }
  for (int o = 1; o <= order; ++o) {
    prev.swap(cur);
    cur[0] = 0.0;
    if (degree >= 1) cur[1] = (o == 1) ? 1.0 : 0.0;
    for (int n = 1; n < degree; ++n) {
      const auto un = static_cast<std::size_t>(n);
      cur[un + 1] = cur[un - 1] + (2.0 * n + 1.0) * prev[un];
    }
  }
  std::copy(cur.begin(), cur.end(), out);
}

std::vector<Section> auto_sections(const Samples& s, double length, int degree) {
  std::vector<Section> out;
  if (s.size() < 2 || !(length > 0.0)) return out;
  const double t0 = s.front().t, t1 = s.back().t;
  // At most one section per sample: a tiny length cannot make a huge loop.
  const auto n = std::clamp<long>(std::lround(std::min((t1 - t0) / length, 1e12)), 1,
                                  static_cast<long>(s.size()));
  const double step = (t1 - t0) / static_cast<double>(n);
  const auto need = static_cast<std::size_t>(degree + 1);
  double start = t0;
  for (long k = 1; k <= n; ++k) {
    const double end = (k == n) ? t1 : t0 + step * static_cast<double>(k);
    auto lo = std::lower_bound(s.begin(), s.end(), start,
                               [](const Sample& a, double t) { return a.t < t; });
    auto hi = std::lower_bound(s.begin(), s.end(), end,
                               [](const Sample& a, double t) { return a.t < t; });
    if (static_cast<std::size_t>(hi - lo) < need && k != n) continue;  // merge into next
    if (static_cast<std::size_t>(hi - lo) < need) {
      if (out.empty()) return out;  // too few samples for even one section
      out.back().end = end;         // too short at the end: extend the previous one
      break;
    }
    out.push_back({start, end, degree});
    start = end;
  }
  return out;
}

std::vector<SectionFit> smooth(Samples& s, const std::vector<Section>& sections_in,
                               const SmoothingOptions& opt) {
  std::vector<SectionFit> report;
  if (s.empty()) return report;
  compute_velocities(s);  // eq. 1 for everything; sections overwrite theirs
  if (sections_in.empty()) return report;
  std::vector<Section> secs = sections_in;
  std::sort(secs.begin(), secs.end(),
            [](const Section& a, const Section& b) { return a.start < b.start; });
  for (std::size_t j = 0; j + 1 < secs.size(); ++j) {
    if (secs[j + 1].start < secs[j].end - kTouch) {
      throw std::invalid_argument("smoothing: sections " + name(secs[j]) + " and " +
                                  name(secs[j + 1]) + " overlap");
    }
  }
  const double t_first = s.front().t, t_last = s.back().t;
  auto index_at = [&](double t) {  // first sample with time >= t
    return static_cast<std::size_t>(
        std::lower_bound(s.begin(), s.end(), t, [](const Sample& a, double v) { return a.t < v; }) -
        s.begin());
  };
  std::size_t j = 0;
  while (j < secs.size()) {
    // Collect one chain of touching sections.
    std::size_t e = j;
    while (e + 1 < secs.size() && secs[e + 1].start <= secs[e].end + kTouch) ++e;
    std::vector<Piece> chain;
    for (std::size_t k = j; k <= e; ++k) {
      Piece pc;
      pc.sec = secs[k];
      if (k > j) pc.sec.start = chain.back().sec.end;  // exact joint
      pc.sec.start = std::max(pc.sec.start, t_first);
      pc.sec.end = std::min(pc.sec.end, t_last);
      const std::size_t lo = index_at(pc.sec.start);
      // Interior joints: a sample exactly at the joint belongs to the right section.
      const std::size_t hi =
          (k == e) ? index_at(std::nextafter(pc.sec.end, INFINITY)) : index_at(pc.sec.end);
      const std::size_t lo2 = (k > j) ? chain.back().first + chain.back().count : lo;
      pc.first = lo2;
      pc.count = hi > lo2 ? hi - lo2 : 0;
      const auto need = static_cast<std::size_t>(pc.sec.degree + 1);
      if (pc.count < need || !(pc.sec.end > pc.sec.start)) {
        throw std::invalid_argument("smoothing: section " + name(secs[k]) + " holds " +
                                    std::to_string(pc.count) + " samples; degree " +
                                    std::to_string(pc.sec.degree) + " needs at least " +
                                    std::to_string(need));
      }
      pc.mid = 0.5 * (pc.sec.start + pc.sec.end);
      pc.half = 0.5 * (pc.sec.end - pc.sec.start);
      if (!chain.empty()) {
        const int dmin = std::min(chain.back().sec.degree, pc.sec.degree);
        chain.back().k_next = std::min(opt.joint_continuity, std::max(dmin - 1, 0));
      }
      chain.push_back(pc);
    }
    fit_chain(s, chain, report);
    j = e + 1;
  }
  if (opt.orientation) {
    std::vector<OrientationSpan> spans;
    spans.reserve(report.size());
    for (const SectionFit& f : report) {
      spans.push_back({f.first, f.count, f.section.degree, f.joined_to_next >= 0});
    }
    const OrientationSmoothing o = smooth_orientations(s, spans);
    for (std::size_t k = 0; k < report.size(); ++k) {
      report[k].orientation_unsmoothed = o.unsmoothed[k];
    }
  }
  // Samples outside all sections keep eq. 1 velocities computed from the
  // (possibly smoothed) neighbours.
  std::vector<bool> inside(s.size(), false);
  for (const SectionFit& f : report) {
    for (std::size_t i = f.first; i < f.first + f.count; ++i) inside[i] = true;
  }
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (inside[i]) continue;
    if (i + 1 < s.size()) {
      s[i].v = (s[i + 1].p - s[i].p) / (s[i + 1].t - s[i].t);
    } else if (i > 0) {
      s[i].v = (s[i].p - s[i - 1].p) / (s[i].t - s[i - 1].t);
    }
  }
  return report;
}

SectionLengthChoice choose_section_length(const Samples& s, int degree,
                                          const WindowFit& fit_window) {
  SectionLengthChoice best;
  if (s.size() < static_cast<std::size_t>(4 * (degree + 1))) return best;
  // A long take is judged on a few windows spread over it, so that the
  // choice costs about as much as smoothing 40 s of samples.
  constexpr std::size_t kWindow = 1200, kWindows = 4;
  std::vector<std::size_t> starts;
  std::size_t size = s.size();
  if (s.size() <= kWindow * kWindows) {
    starts.push_back(0);
  } else {
    size = kWindow;
    const std::size_t stride = (s.size() - kWindow) / (kWindows - 1);
    for (std::size_t w = 0; w < kWindows; ++w) starts.push_back(w * stride);
  }
  const double span = s[size - 1].t - s[0].t;
  const double period = span / static_cast<double>(size - 1);
  Samples fit;
  // Lengths 8, 11.3, 16, ... sample periods (a factor sqrt(2) apart).
  for (double length = 8.0 * period; length <= span * 1.0001; length *= std::sqrt(2.0)) {
    double rss = 0.0, n = 0.0, free = 0.0;
    for (const std::size_t at : starts) {
      const auto from = s.begin() + static_cast<std::ptrdiff_t>(at);
      fit.assign(from, from + static_cast<std::ptrdiff_t>(size));
      const std::vector<SectionFit> fits = fit_window(fit, at, length);
      if (fits.empty()) continue;
      for (std::size_t i = 0; i < size; ++i) rss += (fit[i].p - s[at + i].p).squaredNorm();
      n += static_cast<double>(size);
      for (const SectionFit& f : fits) {
        free += f.section.degree + 1 - (f.joined_to_next >= 0 ? f.joined_to_next + 1 : 0);
      }
    }
    if (!(free < n)) continue;
    const double gcv = n * (rss / 3.0) / ((n - free) * (n - free));
    ++best.candidates;
    if (best.candidates == 1 || gcv < best.gcv_mm2) {
      best.length_s = length;
      best.gcv_mm2 = gcv;
    }
  }
  if (best.candidates < 2) return {};
  return best;
}

SectionLengthChoice choose_section_length(const Samples& s, int degree, int joint_continuity) {
  return choose_section_length(s, degree, [&](Samples& w, std::size_t, double length) {
    const std::vector<Section> secs = auto_sections(w, length, degree);
    if (secs.empty()) return std::vector<SectionFit>{};
    return smooth(w, secs, SmoothingOptions{joint_continuity, false});
  });
}

}  // namespace wandrec::pipeline
