// SPDX-License-Identifier: MIT
#include "pipeline/smoothing.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <array>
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
  Eigen::MatrixXd y;             // (d+1)xC: the fit is R c = y
  Eigen::MatrixXd coef;          // (d+1)xC
  int k_next = -1;               // constraint order to the next piece
  double x_of(double t) const { return (t - mid) / half; }
};

constexpr int kChannels = 3;  // positions only (see fit_chain)

// The least-squares problem of one section reduced to R c = y.
void reduce_piece(const Samples& s, Piece& pc) {
  std::vector<double> x(pc.count);
  Eigen::MatrixX3d B(static_cast<Eigen::Index>(pc.count), 3);
  for (std::size_t r = 0; r < pc.count; ++r) {
    const Sample& v = s[pc.first + r];
    x[r] = pc.x_of(v.t);
    B.row(static_cast<Eigen::Index>(r)) = v.p.transpose();
  }
  LegendreFit fit = reduce_legendre(x, B, pc.sec.degree);
  if (!fit.full_rank) {
    throw std::runtime_error("smoothing: section " + name(pc.sec) +
                             " is rank deficient (samples too clustered for degree " +
                             std::to_string(pc.sec.degree) + ")");
  }
  pc.R = std::move(fit.R);
  pc.y = std::move(fit.y);
}

// The coefficients of joined pieces: each piece's reduced problem
// min |R_j c_j - y_j|^2 under the continuity constraints E_j c_j = F_j c_{j+1}
// at each joint. With the multipliers l_j of the joints,
//   c_j = cbar_j - R_j^-1 R_j^-T (E_j^T l_j - F_{j-1}^T l_{j-1}),  cbar_j = R_j^-1 y_j,
// and the constraints become a block-tridiagonal symmetric positive definite
// system in the l_j (blocks of at most 4x4), solved by block Cholesky in one
// sweep: linear in the number of pieces.
void solve_joined(std::vector<Piece>& chain) {
  using Mat = Eigen::MatrixXd;
  const std::size_t J = chain.size() - 1;  // joints
  // E_j R_j^-1 (left side of joint j) and F_j R_{j+1}^-1 (its right side).
  std::vector<Mat> E(J), F(J), P(J), Q(J);
  std::vector<double> bl, br;
  for (std::size_t j = 0; j < J; ++j) {
    const Piece& L = chain[j];
    const Piece& Rp = chain[j + 1];
    const double tau = L.sec.end;
    const int rows = L.k_next + 1;
    E[j].resize(rows, L.sec.degree + 1);
    F[j].resize(rows, Rp.sec.degree + 1);
    bl.resize(static_cast<std::size_t>(L.sec.degree + 1));
    br.resize(static_cast<std::size_t>(Rp.sec.degree + 1));
    for (int o = 0; o < rows; ++o) {
      // d^o/dt^o = (1/half)^o d^o/dx^o; rows scaled by L.half^o.
      legendre_basis(L.x_of(tau), L.sec.degree, o, bl.data());
      legendre_basis(Rp.x_of(tau), Rp.sec.degree, o, br.data());
      const double scale_r = std::pow(L.half / Rp.half, o);
      for (std::size_t c = 0; c < bl.size(); ++c) E[j](o, static_cast<Eigen::Index>(c)) = bl[c];
      for (std::size_t c = 0; c < br.size(); ++c) {
        F[j](o, static_cast<Eigen::Index>(c)) = br[c] * scale_r;
      }
    }
    // X R^-1 = (R^-T X^T)^T
    P[j] = L.R.triangularView<Eigen::Upper>().transpose().solve(E[j].transpose()).transpose();
    Q[j] = Rp.R.triangularView<Eigen::Upper>().transpose().solve(F[j].transpose()).transpose();
  }
  // Unconstrained solutions and the right-hand sides E_j cbar_j - F_j cbar_{j+1}.
  for (Piece& pc : chain) pc.coef = pc.R.triangularView<Eigen::Upper>().solve(pc.y);
  // Forward sweep: D_j = P_j P_j^T + Q_j Q_j^T, below-diagonal -P_j Q_{j-1}^T.
  std::vector<Eigen::LLT<Mat>> diag(J);
  std::vector<Mat> lower(J), z(J);  // L_{j,j-1} and the forward-solved right-hand side
  for (std::size_t j = 0; j < J; ++j) {
    Mat D = P[j] * P[j].transpose() + Q[j] * Q[j].transpose();
    Mat rhs = E[j] * chain[j].coef - F[j] * chain[j + 1].coef;
    if (j > 0) {
      // L_{j,j-1} = B_j L_{j-1}^-T with B_j = -P_j Q_{j-1}^T.
      const Mat B = -(P[j] * Q[j - 1].transpose());
      lower[j] = diag[j - 1].matrixL().solve(B.transpose()).transpose();
      D -= lower[j] * lower[j].transpose();
      rhs -= lower[j] * z[j - 1];
    }
    diag[j].compute(D);
    if (diag[j].info() != Eigen::Success) {
      throw std::runtime_error("smoothing: joined sections from " + name(chain.front().sec) +
                               " to " + name(chain.back().sec) + " give a singular system");
    }
    z[j] = diag[j].matrixL().solve(rhs);
  }
  // Back substitution for the multipliers.
  std::vector<Mat> lambda(J);
  for (std::size_t j = J; j-- > 0;) {
    Mat r = z[j];
    if (j + 1 < J) r -= lower[j + 1].transpose() * lambda[j + 1];
    lambda[j] = diag[j].matrixU().solve(r);
  }
  // c_j = cbar_j - R_j^-1 (P_j^T l_j - Q_{j-1}^T l_{j-1}).
  for (std::size_t j = 0; j <= J; ++j) {
    Piece& pc = chain[j];
    Mat g = Mat::Zero(pc.sec.degree + 1, kChannels);
    if (j < J) g += P[j].transpose() * lambda[j];
    if (j > 0) g -= Q[j - 1].transpose() * lambda[j - 1];
    pc.coef -= pc.R.triangularView<Eigen::Upper>().solve(g);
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
    // D P_{n+1} = D P_{n-1} + (2n+1) P_n
    b1[0] = 0.0;
    if (n > 1) b1[1] = 1.0;
    for (std::size_t k = 1; k + 1 < n; ++k) b1[k + 1] = b1[k - 1] + (2.0 * k + 1.0) * b0[k];
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), dp = Eigen::Vector3d::Zero();
    for (std::size_t a = 0; a < n; ++a) {
      const auto row = static_cast<Eigen::Index>(a);
      p += b0[a] * Eigen::Vector3d(pc.coef(row, 0), pc.coef(row, 1), pc.coef(row, 2));
      dp += b1[a] * Eigen::Vector3d(pc.coef(row, 0), pc.coef(row, 1), pc.coef(row, 2));
    }
    sq += (p - x.p).squaredNorm();
    x.p = p;
    x.v = dp / pc.half;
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
  if (degree < 0 || degree > kMaxDegree) {
    throw std::invalid_argument("legendre_basis: degree " + std::to_string(degree) +
                                " outside 0.." + std::to_string(kMaxDegree));
  }
  // (n+1) P_{n+1} = (2n+1) x P_n - n P_{n-1}, with the factors from a table.
  static const auto factor = [] {
    std::array<std::array<double, 2>, kMaxDegree + 1> f{};
    for (std::size_t n = 1; n <= kMaxDegree; ++n) {
      const auto d = static_cast<double>(n);
      f[n] = {(2.0 * d + 1.0) / (d + 1.0), d / (d + 1.0)};
    }
    return f;
  }();
  out[0] = 1.0;
  if (degree >= 1) out[1] = x;
  for (int n = 1; n < degree; ++n) {
    const auto& f = factor[static_cast<std::size_t>(n)];
    out[n + 1] = f[0] * x * out[n] - f[1] * out[n - 1];
  }
  if (order == 0) return;
  // D^o P_{n+1} = D^o P_{n-1} + (2n+1) D^{o-1} P_n for o >= 1, with P_{-1} = 0;
  // each order is built in `out` from the previous one.
  // Written before it is read: not zeroed, this runs once per sample.
  std::array<double, kMaxDegree + 1> prev;  // NOLINT(cppcoreguidelines-pro-type-member-init)
  for (int o = 1; o <= order; ++o) {
    std::copy(out, out + degree + 1, prev.begin());
    out[0] = 0.0;
    if (degree >= 1) out[1] = (o == 1) ? 1.0 : 0.0;
    for (int n = 1; n < degree; ++n) out[n + 1] = out[n - 1] + (2.0 * n + 1.0) * prev[n];
  }
}

namespace {

// G = A^T A and AtB = A^T B for A(r, k) = P_k(x_r), with N = degree + 1
// known at compile time (unrolled, vectorised) or not (Eigen::Dynamic).
template <int N>
void gram_n(std::span<const double> x, const Eigen::MatrixX3d& B, int degree, Eigen::MatrixXd& G,
            Eigen::MatrixXd& AtB) {
  const int n = degree + 1;
  Eigen::Matrix<double, N, N> g = Eigen::Matrix<double, N, N>::Zero(n, n);
  Eigen::Matrix<double, N, 3> atb = Eigen::Matrix<double, N, 3>::Zero(n, 3);
  Eigen::Matrix<double, N, 1, 0, (N == Eigen::Dynamic ? kMaxDegree + 1 : N), 1> b(n);
  for (std::size_t r = 0; r < x.size(); ++r) {
    legendre_basis(x[r], degree, 0, b.data());
    g.noalias() += b * b.transpose();
    atb.noalias() += b * B.row(static_cast<Eigen::Index>(r));
  }
  G = g;
  AtB = atb;
}

void gram(std::span<const double> x, const Eigen::MatrixX3d& B, int degree, Eigen::MatrixXd& G,
          Eigen::MatrixXd& AtB) {
  switch (degree) {
    case 1: return gram_n<2>(x, B, degree, G, AtB);
    case 2: return gram_n<3>(x, B, degree, G, AtB);
    case 3: return gram_n<4>(x, B, degree, G, AtB);
    case 4: return gram_n<5>(x, B, degree, G, AtB);
    case 5: return gram_n<6>(x, B, degree, G, AtB);
    case 6: return gram_n<7>(x, B, degree, G, AtB);
    case 7: return gram_n<8>(x, B, degree, G, AtB);
    default: return gram_n<Eigen::Dynamic>(x, B, degree, G, AtB);
  }
}

}  // namespace

LegendreFit reduce_legendre(std::span<const double> x, const Eigen::MatrixX3d& B, int degree) {
  const int n = degree + 1;
  const auto m = static_cast<Eigen::Index>(x.size());
  LegendreFit out;
  // Normal equations first: the Legendre basis keeps A^T A well conditioned
  // on samples spread over [-1, 1], and building it costs one pass.
  Eigen::MatrixXd G, AtB;
  gram(x, B, degree, G, AtB);
  const Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt(G);
  // Trusted while the condition of A stays under about 1e3 (of A^T A, 1e6):
  // the coefficients then agree with the QR solution to about 1e-10.
  if (llt.info() == Eigen::Success && llt.rcond() > 1e-6) {
    out.R = llt.matrixU();
    out.y = llt.matrixL().solve(AtB);
    return out;
  }
  // Clustered samples: Householder QR of A itself.
  Eigen::MatrixXd A(m, n);
  std::vector<double> basis(static_cast<std::size_t>(n));
  for (Eigen::Index r = 0; r < m; ++r) {
    legendre_basis(x[static_cast<std::size_t>(r)], degree, 0, basis.data());
    for (int c = 0; c < n; ++c) A(r, c) = basis[static_cast<std::size_t>(c)];
  }
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  out.R = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  out.y = (qr.householderQ().transpose() * B).topRows(n);
  const double diag_min = out.R.diagonal().cwiseAbs().minCoeff();
  const double diag_max = out.R.diagonal().cwiseAbs().maxCoeff();
  out.full_rank = diag_min > 1e-10 * diag_max;
  return out;
}

double median_period(const Samples& s) {
  std::vector<double> dt(s.size() - 1);
  for (std::size_t i = 1; i < s.size(); ++i) dt[i - 1] = s[i].t - s[i - 1].t;
  auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
  std::nth_element(dt.begin(), mid, dt.end());
  return *mid;
}

namespace {

// Joined sections of about `length` over the samples [lo, hi) (one run
// without a gap), appended to `out`; none when the run holds too few.
void run_sections(Samples::const_iterator lo_it, Samples::const_iterator hi_it, double length,
                  int degree, std::vector<Section>& out) {
  if (hi_it - lo_it < 2) return;
  const double t0 = lo_it->t, t1 = (hi_it - 1)->t;
  // At most one section per sample: a tiny length cannot make a huge loop.
  const auto n = std::clamp<long>(std::lround(std::min((t1 - t0) / length, 1e12)), 1,
                                  static_cast<long>(hi_it - lo_it));
  const double step = (t1 - t0) / static_cast<double>(n);
  const auto need = static_cast<std::size_t>(degree + 1);
  const std::size_t first = out.size();
  double start = t0;
  for (long k = 1; k <= n; ++k) {
    const double end = (k == n) ? t1 : t0 + step * static_cast<double>(k);
    auto lo =
        std::lower_bound(lo_it, hi_it, start, [](const Sample& a, double t) { return a.t < t; });
    auto hi =
        std::lower_bound(lo_it, hi_it, end, [](const Sample& a, double t) { return a.t < t; });
    if (static_cast<std::size_t>(hi - lo) < need && k != n) continue;  // merge into next
    if (static_cast<std::size_t>(hi - lo) < need) {
      if (out.size() == first) return;  // too few samples for even one section
      out.back().end = end;             // too short at the end: extend the previous one
      break;
    }
    out.push_back({start, end, degree});
    start = end;
  }
}

}  // namespace

std::vector<Section> auto_sections(const Samples& s, double length, int degree) {
  std::vector<Section> out;
  if (s.size() < 2 || !(length > 0.0)) return out;
  // Runs between gaps: no section spans a stretch without samples, where a
  // polynomial fitted to the samples on both sides would swing freely.
  const double gap = kGapPeriods * median_period(s);
  auto from = s.begin();
  for (auto it = s.begin() + 1; it != s.end(); ++it) {
    if (it->t - (it - 1)->t <= gap) continue;
    run_sections(from, it, length, degree, out);
    from = it;
  }
  run_sections(from, s.end(), length, degree, out);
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
