// SPDX-License-Identifier: MIT
#include "pipeline/smoothing.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/number_format.hpp"
#include "pipeline/median.hpp"
#include "pipeline/orientation_smoothing.hpp"
#include "pipeline/velocity.hpp"

namespace wandrec::pipeline {
namespace {

constexpr double kTouch = 1e-9;  // seconds: sections this close are joined

std::string name(const Section& s) {
  return format_double(s.start) + ":" + format_double(s.end) + ":" + std::to_string(s.degree);
}

// (n+1) P_{n+1} = (2n+1) x P_n - n P_{n-1}: the factors (2n+1)/(n+1) and n/(n+1).
constexpr auto kFactor = [] {
  std::array<std::array<double, 2>, kMaxDegree + 1> f{};
  for (std::size_t n = 1; n <= kMaxDegree; ++n) {
    const auto d = static_cast<double>(n);
    f[n] = {(2.0 * d + 1.0) / (d + 1.0), d / (d + 1.0)};
  }
  return f;
}();

constexpr int kChannels = 3;  // positions only (see fit_chain)

// Matrices of a fit with N = degree + 1 coefficients: known at compile time
// for the common degrees (fixed size, unrolled, no allocation), or not
// (Eigen::Dynamic).
template <int N>
using Square = Eigen::Matrix<double, N, N>;
template <int N>
using Coefs = Eigen::Matrix<double, N, kChannels>;
template <int N>
using Basis = Eigen::Matrix<double, N, 1, 0, (N == Eigen::Dynamic ? kMaxDegree + 1 : N), 1>;

// P_0..P_degree at x (legendre_basis with order 0).
template <int N>
inline void basis_at(double x, int degree, double* out) {
  if constexpr (N == Eigen::Dynamic) {
    legendre_basis(x, degree, 0, out);
  } else {
    out[0] = 1.0;
    if constexpr (N > 1) out[1] = x;
#pragma GCC unroll 8
    for (int n = 1; n + 1 < N; ++n) {
      const auto& f = kFactor[static_cast<std::size_t>(n)];
      out[n + 1] = f[0] * x * out[n] - f[1] * out[n - 1];
    }
  }
  (void)degree;
}

// `f.template operator()<N>()` with N = degree + 1 as a constant for the
// common degrees, Eigen::Dynamic otherwise (degree 6 among them: GCC warns
// of Eigen's condition estimate at 7x7).
template <class F>
decltype(auto) with_size(int degree, F&& f) {
  switch (degree) {
    case 1: return f.template operator()<2>();
    case 2: return f.template operator()<3>();
    case 3: return f.template operator()<4>();
    case 4: return f.template operator()<5>();
    case 5: return f.template operator()<6>();
    case 7: return f.template operator()<8>();
    default: return f.template operator()<Eigen::Dynamic>();
  }
}

// Whether the reciprocal condition of the symmetric matrix g in the 1-norm
// is surely over 1e-6, so that LLT::rcond() (which estimates it from
// below: its estimate of the inverse's norm never exceeds the norm) would
// say so too: by Gershgorin's discs the smallest eigenvalue is at least
// lo, so |g^-1|_1 <= sqrt(n) |g^-1|_2 <= sqrt(n) / lo, with a margin of 2
// for rounding. The Legendre basis on samples spread over [-1, 1] gives a
// nearly diagonal g, where this holds without the estimate's solves.
template <class Mat>
bool surely_conditioned(const Mat& g) {
  const Eigen::Index n = g.rows();
  double lo = INFINITY, norm1 = 0.0;
  for (Eigen::Index c = 0; c < n; ++c) {
    const double column = g.col(c).cwiseAbs().sum();
    norm1 = std::max(norm1, column);
    lo = std::min(lo, 2.0 * g(c, c) - column);  // g_cc - the rest of its column (g symmetric)
  }
  return lo > 2e-6 * norm1 * std::sqrt(static_cast<double>(n));
}

// The normal equations G = A^T A, AtB = A^T B of A(r, k) = P_k(x_r) over
// the rows that `row(r, x_r, b_r)` gives, reduced to R c = y by Cholesky.
// The Legendre basis keeps A^T A well conditioned on samples spread over
// [-1, 1], and building it costs one pass; false when the factor's
// condition estimate says they would lose digits (then QR, qr_fit).
template <int N, class Row>
bool normal_fit(std::size_t m, int degree, const Row& row, Square<N>& R, Coefs<N>& y) {
  const int n = degree + 1;
  Square<N> g = Square<N>::Zero(n, n);
  Coefs<N> atb = Coefs<N>::Zero(n, kChannels);
  // The rows' bases a block at a time, then summed in row order: the
  // basis recurrences of a block's rows do not wait on each other.
  constexpr std::size_t kBlockRows = 32;
  std::array<Basis<N>, kBlockRows> b;
  for (Basis<N>& x : b) x.resize(n);
  std::array<Eigen::Vector3d, kBlockRows> v;
  for (std::size_t r0 = 0; r0 < m; r0 += kBlockRows) {
    const std::size_t rows = std::min(kBlockRows, m - r0);
    for (std::size_t k = 0; k < rows; ++k) {
      double x = 0.0;
      row(r0 + k, x, v[k]);
      basis_at<N>(x, degree, b[k].data());
    }
    for (std::size_t k = 0; k < rows; ++k) {
      g.noalias() += b[k] * b[k].transpose();
      atb.noalias() += b[k] * v[k].transpose();
    }
  }
  const Eigen::LLT<Square<N>, Eigen::Lower> llt(g);
  // Trusted while the condition of A stays under about 1e3 (of A^T A, 1e6):
  // the coefficients then agree with the QR solution to about 1e-10.
  if (llt.info() == Eigen::Success && (surely_conditioned(g) || llt.rcond() > 1e-6)) {
    R = llt.matrixU();
    y = llt.matrixL().solve(atb);
    return true;
  }
  return false;
}

// Clustered samples: Householder QR of A itself.
LegendreFit qr_fit(std::span<const double> x, const Eigen::MatrixX3d& B, int degree) {
  const int n = degree + 1;
  const auto m = static_cast<Eigen::Index>(x.size());
  LegendreFit out;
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

// X := X R^-1 for R upper triangular (each row of X solved against R^T).
template <class MatR, class MatX>
void right_solve_upper(const MatR& R, MatX& X) {
  const Eigen::Index n = R.cols();
  for (Eigen::Index r = 0; r < X.rows(); ++r) {
    for (Eigen::Index c = 0; c < n; ++c) {
      double acc = X(r, c);
      for (Eigen::Index k = 0; k < c; ++k) acc -= X(r, k) * R(k, c);
      X(r, c) = acc / R(c, c);
    }
  }
}

// X := R^-1 X for R upper triangular (back substitution, column by column).
template <class MatR, class MatX>
void left_solve_upper(const MatR& R, MatX& X) {
  const Eigen::Index n = R.cols();
  for (Eigen::Index c = 0; c < X.cols(); ++c) {
    for (Eigen::Index r = n; r-- > 0;) {
      double acc = X(r, c);
      for (Eigen::Index k = r + 1; k < n; ++k) acc -= R(r, k) * X(k, c);
      X(r, c) = acc / R(r, r);
    }
  }
}

// The Cholesky factor L (lower, in place) of the symmetric positive
// definite n x n matrix A; false when a pivot is not positive.
template <class Mat>
bool cholesky_lower(Mat& A, Eigen::Index n) {
  for (Eigen::Index c = 0; c < n; ++c) {
    double d = A(c, c);
    for (Eigen::Index k = 0; k < c; ++k) d -= A(c, k) * A(c, k);
    if (d <= 0.0) return false;  // as Eigen::LLT: not positive definite
    d = std::sqrt(d);
    A(c, c) = d;
    for (Eigen::Index r = c + 1; r < n; ++r) {
      double acc = A(r, c);
      for (Eigen::Index k = 0; k < c; ++k) acc -= A(r, k) * A(c, k);
      A(r, c) = acc / d;
    }
  }
  return true;
}

// X := L^-1 X (forward substitution, column by column).
template <class MatL, class MatX>
void lower_solve(const MatL& L, MatX& X) {
  const Eigen::Index n = X.rows();
  for (Eigen::Index c = 0; c < X.cols(); ++c) {
    for (Eigen::Index r = 0; r < n; ++r) {
      double acc = X(r, c);
      for (Eigen::Index k = 0; k < r; ++k) acc -= L(r, k) * X(k, c);
      X(r, c) = acc / L(r, r);
    }
  }
}

// One section of a chain, being fitted.
struct Span {
  Section sec;
  std::size_t first = 0, count = 0;
  double half = 1.0, mid = 0.0;  // x = (t - mid) / half
  int k_next = -1;               // constraint order to the next piece
  double x_of(double t) const { return (t - mid) / half; }
};

template <int N>
struct Piece : Span {
  Square<N> R;    // (d+1)x(d+1) upper triangular
  Coefs<N> y;     // (d+1)xC: the fit is R c = y
  Coefs<N> coef;  // (d+1)xC
};

// The least-squares problem of one section reduced to R c = y.
template <int N>
void reduce_piece(const Samples& s, Piece<N>& pc) {
  const int degree = pc.sec.degree;
  const auto row = [&](std::size_t r, double& x, Eigen::Vector3d& v) {
    const Sample& smp = s[pc.first + r];
    x = pc.x_of(smp.t);
    v = smp.p;
  };
  if (normal_fit<N>(pc.count, degree, row, pc.R, pc.y)) return;
  std::vector<double> x(pc.count);
  Eigen::MatrixX3d B(static_cast<Eigen::Index>(pc.count), 3);
  for (std::size_t r = 0; r < pc.count; ++r) {
    Eigen::Vector3d v;
    row(r, x[r], v);
    B.row(static_cast<Eigen::Index>(r)) = v.transpose();
  }
  LegendreFit fit = qr_fit(x, B, degree);
  if (!fit.full_rank) {
    throw std::runtime_error("smoothing: section " + name(pc.sec) +
                             " is rank deficient (samples too clustered for degree " +
                             std::to_string(degree) + ")");
  }
  pc.R = fit.R;
  pc.y = fit.y;
}

// The coefficients of joined pieces: each piece's reduced problem
// min |R_j c_j - y_j|^2 under the continuity constraints E_j c_j = F_j c_{j+1}
// at each joint. With the multipliers l_j of the joints,
//   c_j = cbar_j - R_j^-1 R_j^-T (E_j^T l_j - F_{j-1}^T l_{j-1}),  cbar_j = R_j^-1 y_j,
// and the constraints become a block-tridiagonal symmetric positive definite
// system in the l_j (blocks of at most 4x4), solved by block Cholesky in one
// sweep: linear in the number of pieces.
template <int N>
void solve_joined(std::vector<Piece<N>>& chain) {
  constexpr int kMaxRows = 4;  // C^3 joints at most
  using Rows = Eigen::Matrix<double, Eigen::Dynamic, N, 0, kMaxRows, N>;
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxRows>;
  using SmallRhs = Eigen::Matrix<double, Eigen::Dynamic, kChannels, 0, kMaxRows, kChannels>;
  const std::size_t J = chain.size() - 1;  // joints
  // E_j R_j^-1 (left side of joint j) and F_j R_{j+1}^-1 (its right side).
  std::vector<Rows> E(J), F(J), P(J), Q(J);
  std::array<double, kMaxDegree + 1> bl{}, br{};
  for (std::size_t j = 0; j < J; ++j) {
    const Piece<N>& L = chain[j];
    const Piece<N>& Rp = chain[j + 1];
    const double tau = L.sec.end;
    const int rows = L.k_next + 1;
    E[j].resize(rows, L.sec.degree + 1);
    F[j].resize(rows, Rp.sec.degree + 1);
    for (int o = 0; o < rows; ++o) {
      // d^o/dt^o = (1/half)^o d^o/dx^o; rows scaled by L.half^o.
      legendre_basis(L.x_of(tau), L.sec.degree, o, bl.data());
      legendre_basis(Rp.x_of(tau), Rp.sec.degree, o, br.data());
      const double scale_r = std::pow(L.half / Rp.half, o);
      for (int c = 0; c <= L.sec.degree; ++c) E[j](o, c) = bl[static_cast<std::size_t>(c)];
      for (int c = 0; c <= Rp.sec.degree; ++c) {
        F[j](o, c) = br[static_cast<std::size_t>(c)] * scale_r;
      }
    }
    P[j] = E[j];
    right_solve_upper(L.R, P[j]);
    Q[j] = F[j];
    right_solve_upper(Rp.R, Q[j]);
  }
  // Unconstrained solutions and the right-hand sides E_j cbar_j - F_j cbar_{j+1}.
  for (Piece<N>& pc : chain) {
    pc.coef = pc.y;
    left_solve_upper(pc.R, pc.coef);
  }
  // Forward sweep: D_j = P_j P_j^T + Q_j Q_j^T, below-diagonal -P_j Q_{j-1}^T,
  // with the blocks' Cholesky factors L_j (at most 4x4: plain loops).
  std::vector<Small> diag(J);   // L_j
  std::vector<Small> lower(J);  // L_{j,j-1}
  std::vector<SmallRhs> z(J);   // the forward-solved right-hand side
  for (std::size_t j = 0; j < J; ++j) {
    const Eigen::Index rows = P[j].rows();
    Small D = P[j] * P[j].transpose() + Q[j] * Q[j].transpose();
    SmallRhs rhs = E[j] * chain[j].coef - F[j] * chain[j + 1].coef;
    if (j > 0) {
      // L_{j,j-1} = B_j L_{j-1}^-T with B_j = -P_j Q_{j-1}^T.
      Small& X = lower[j];
      X = -(P[j] * Q[j - 1].transpose());
      right_solve_upper(diag[j - 1].transpose(), X);  // X L^-T
      D.noalias() -= X * X.transpose();
      rhs.noalias() -= X * z[j - 1];
    }
    if (!cholesky_lower(D, rows)) {
      throw std::runtime_error("smoothing: joined sections from " + name(chain.front().sec) +
                               " to " + name(chain.back().sec) + " give a singular system");
    }
    diag[j] = D;
    lower_solve(diag[j], rhs);
    z[j] = rhs;
  }
  // Back substitution for the multipliers.
  std::vector<SmallRhs> lambda(J);
  for (std::size_t j = J; j-- > 0;) {
    SmallRhs r = z[j];
    if (j + 1 < J) r.noalias() -= lower[j + 1].transpose() * lambda[j + 1];
    left_solve_upper(diag[j].transpose(), r);  // L^-T r
    lambda[j] = r;
  }
  // c_j = cbar_j - R_j^-1 (P_j^T l_j - Q_{j-1}^T l_{j-1}).
  for (std::size_t j = 0; j <= J; ++j) {
    Piece<N>& pc = chain[j];
    Coefs<N> g = Coefs<N>::Zero(pc.sec.degree + 1, kChannels);
    if (j < J) g += P[j].transpose() * lambda[j];
    if (j > 0) g -= Q[j - 1].transpose() * lambda[j - 1];
    left_solve_upper(pc.R, g);
    pc.coef -= g;
  }
}

// The fitted positions and velocities written into the samples of `pc`,
// and what the section reports.
template <int N>
SectionFit evaluate_piece(Samples& s, const Piece<N>& pc) {
  const int degree = pc.sec.degree;
  const auto n = static_cast<std::size_t>(N == Eigen::Dynamic ? degree + 1 : N);
  // Written before they are read.
  std::array<double, (N == Eigen::Dynamic ? kMaxDegree + 1 : N)> b0, b1;  // NOLINT
  double sq = 0.0;
  for (std::size_t r = 0; r < pc.count; ++r) {
    Sample& x = s[pc.first + r];
    const double xx = pc.x_of(x.t);
    basis_at<N>(xx, degree, b0.data());
    // D P_{n+1} = D P_{n-1} + (2n+1) P_n
    b1[0] = 0.0;
    if (n > 1) b1[1] = 1.0;
#pragma GCC unroll 8
    for (std::size_t k = 1; k + 1 < n; ++k) b1[k + 1] = b1[k - 1] + (2.0 * k + 1.0) * b0[k];
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), dp = Eigen::Vector3d::Zero();
#pragma GCC unroll 8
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
template <int N>
void fit_chain(Samples& s, const std::vector<Span>& spans, std::vector<SectionFit>& report) {
  std::vector<Piece<N>> chain(spans.size());
  for (std::size_t k = 0; k < spans.size(); ++k) {
    static_cast<Span&>(chain[k]) = spans[k];
    reduce_piece(s, chain[k]);
  }
  if (chain.size() == 1) {
    Piece<N>& pc = chain.front();
    pc.coef = pc.y;
    left_solve_upper(pc.R, pc.coef);
  } else {
    solve_joined(chain);
  }
  for (const Piece<N>& pc : chain) report.push_back(evaluate_piece(s, pc));
}

// A chain of one degree with its size known at compile time, else dynamic.
void fit_chain(Samples& s, const std::vector<Span>& spans, std::vector<SectionFit>& report) {
  const int degree = spans.front().sec.degree;
  const bool one_degree = std::all_of(spans.begin(), spans.end(),
                                      [&](const Span& x) { return x.sec.degree == degree; });
  if (!one_degree) return fit_chain<Eigen::Dynamic>(s, spans, report);
  with_size(degree, [&]<int N>() { fit_chain<N>(s, spans, report); });
}

}  // namespace

void legendre_basis(double x, int degree, int order, double* out) {
  if (degree < 0 || degree > kMaxDegree) {
    throw std::invalid_argument("legendre_basis: degree " + std::to_string(degree) +
                                " outside 0.." + std::to_string(kMaxDegree));
  }
  out[0] = 1.0;
  if (degree >= 1) out[1] = x;
  for (int n = 1; n < degree; ++n) {
    const auto& f = kFactor[static_cast<std::size_t>(n)];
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

LegendreFit reduce_legendre(std::span<const double> x, const Eigen::MatrixX3d& B, int degree) {
  LegendreFit out;
  const auto row = [&](std::size_t r, double& xr, Eigen::Vector3d& v) {
    xr = x[r];
    v = B.row(static_cast<Eigen::Index>(r)).transpose();
  };
  const bool normal = with_size(degree, [&]<int N>() {
    Square<N> R;
    Coefs<N> y;
    if (!normal_fit<N>(x.size(), degree, row, R, y)) return false;
    out.R = R;
    out.y = y;
    return true;
  });
  return normal ? out : qr_fit(x, B, degree);
}

double median_period(const Samples& s) {
  std::vector<double> dt(s.size() - 1);
  for (std::size_t i = 1; i < s.size(); ++i) dt[i - 1] = s[i].t - s[i - 1].t;
  return upper_median(dt);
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
  std::vector<Span> chain_spans;
  std::size_t j = 0;
  while (j < secs.size()) {
    // Collect one chain of touching sections.
    std::size_t e = j;
    while (e + 1 < secs.size() && secs[e + 1].start <= secs[e].end + kTouch) ++e;
    std::vector<Span>& chain = chain_spans;
    chain.clear();
    for (std::size_t k = j; k <= e; ++k) {
      Span pc;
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
  // Lengths 8, 11.3, 16, ... sample periods (a factor sqrt(2) apart).
  std::vector<double> lengths;
  for (double length = 8.0 * period; length <= span * 1.0001; length *= std::sqrt(2.0)) {
    lengths.push_back(length);
  }
  Samples fit;
  // The score of lengths[k], NaN when the fit has no degrees of freedom left.
  auto score = [&](std::size_t k) {
    double rss = 0.0, n = 0.0, free = 0.0;
    for (const std::size_t at : starts) {
      const auto from = s.begin() + static_cast<std::ptrdiff_t>(at);
      fit.assign(from, from + static_cast<std::ptrdiff_t>(size));
      const std::vector<SectionFit> fits = fit_window(fit, at, lengths[k]);
      if (fits.empty()) continue;
      for (std::size_t i = 0; i < size; ++i) rss += (fit[i].p - s[at + i].p).squaredNorm();
      n += static_cast<double>(size);
      for (const SectionFit& f : fits) {
        free += f.section.degree + 1 - (f.joined_to_next >= 0 ? f.joined_to_next + 1 : 0);
      }
    }
    if (!(free < n)) return std::numeric_limits<double>::quiet_NaN();
    return n * (rss / 3.0) / ((n - free) * (n - free));
  };
  std::size_t best_k = 0;
  auto consider = [&](std::size_t k) {
    const double gcv = score(k);
    if (std::isnan(gcv)) return gcv;
    ++best.candidates;
    // Of equal scores (a length past every piece's span fits as the
    // shorter one does) the shorter length.
    if (best.candidates == 1 || gcv < best.gcv_mm2 || (gcv == best.gcv_mm2 && k < best_k)) {
      best.length_s = lengths[k];
      best.gcv_mm2 = gcv;
      best_k = k;
    }
    return gcv;
  };
  // The score falls to one minimum and then rises steeply (motion cut
  // away). Every other length is tried until two rises in a row past the
  // best; then the two lengths beside the best.
  int rises = 0;
  double last = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < lengths.size(); k += 2) {
    const double gcv = consider(k);
    if (std::isnan(gcv)) continue;
    rises = gcv > last ? rises + 1 : 0;
    last = gcv;
    if (rises == 2 && gcv > best.gcv_mm2) break;
  }
  if (best.candidates == 0) return {};
  const std::size_t coarse = best_k;
  if (coarse > 0) consider(coarse - 1);
  if (coarse + 1 < lengths.size()) consider(coarse + 1);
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
