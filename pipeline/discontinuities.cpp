// SPDX-License-Identifier: MIT
#include "pipeline/discontinuities.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "common/number_format.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/keyframes.hpp"
#include "pipeline/noise.hpp"
#include "pipeline/orientation.hpp"

namespace wandrec::pipeline {
namespace {

// Columns of the jump model: 1, x, x^2, x+, x+^2 (the speed model uses the
// first three).
constexpr int kJumpCols = 5;
constexpr int kSpeedCols = 3;
constexpr std::size_t kMinSide = 3;  // fewest samples on a side for a jump fit
constexpr std::size_t kMinGap = 4;   // fewest samples from one break to the next
// Relative step difference below which a window counts as uniformly
// sampled (camera clock jitter); a dropped frame is over it.
constexpr double kUniformTol = 0.05;

// Least-squares weights of one window: coef = W * Y, with the variance
// factor of every coefficient (diagonal of (X^T X)^-1).
struct WindowFit {
  // cols x (L + R + 1), row-major: each coefficient's weights contiguous
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> W;
  Eigen::VectorXd var;  // cols
};

WindowFit fit_weights(const std::vector<double>& x, int cols) {
  const auto m = static_cast<Eigen::Index>(x.size());
  WindowFit f;
  Eigen::MatrixXd X(m, cols);
  for (Eigen::Index r = 0; r < m; ++r) {
    const double xi = x[static_cast<std::size_t>(r)];
    const double xp = std::max(xi, 0.0);
    const double all[kJumpCols] = {1.0, xi, xi * xi, xp, xp * xp};
    for (int c = 0; c < cols; ++c) X(r, c) = all[c];
  }
  const Eigen::MatrixXd M = X.transpose() * X;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(M);
  const Eigen::MatrixXd Minv = ldlt.solve(Eigen::MatrixXd::Identity(cols, cols));
  f.W = Minv * X.transpose();
  f.var = Minv.diagonal();
  return f;
}

// The scale h of the window i-L .. i+R: its longer side, seconds.
double window_scale(const Samples& s, std::size_t i, std::size_t L, std::size_t R) {
  return std::max(s[i + R].t - s[i].t, s[i].t - s[i - L].t);
}

// Window offsets x_k = (t_k - t_i) / h for samples i-L .. i+R, h the longer side.
std::vector<double> offsets(const Samples& s, std::size_t i, std::size_t L, std::size_t R,
                            double& h) {
  h = window_scale(s, i, L, R);
  std::vector<double> x;
  x.reserve(L + R + 1);
  for (std::size_t k = i - L; k <= i + R; ++k) x.push_back((s[k].t - s[i].t) / h);
  return x;
}

// bad[m] counts the samples k < m whose two steps differ (k = 1 .. n-2).
std::vector<std::size_t> uneven_steps(const Samples& s) {
  std::vector<std::size_t> bad(s.size() + 1, 0);
  for (std::size_t k = 1; k + 1 < s.size(); ++k) {
    const double a = s[k].t - s[k - 1].t, b = s[k + 1].t - s[k].t;
    bad[k + 1] = bad[k] + (std::abs(b - a) > kUniformTol * a ? 1 : 0);
  }
  return bad;
}

// Uniform sample windows share their weights: x_k = (k - i) / max(L, R).
class Windows {
 public:
  // `bad` as uneven_steps(s) gives it
  Windows(const Samples& s, const std::vector<std::size_t>& bad, int cols)
      : s_(s), cols_(cols), bad_(bad) {}

  // Whether samples first .. last are evenly stepped: the steps k-1 -> k ->
  // k+1 agree at k = first+1 .. last-1.
  bool uniform(std::size_t first, std::size_t last) const {
    return last < first + 2 || bad_[last] == bad_[first + 1];
  }

  // Weights for the window i-L .. i+R and its scale h (seconds).
  const WindowFit& at(std::size_t i, std::size_t L, std::size_t R, double& h) {
    if (uniform(i - L, i + R)) {
      const std::size_t side = std::max(L, R);
      h = window_scale(s_, i, L, R);
      std::optional<WindowFit>& fit = cache_[L * (kBreakWindow + 1) + R];
      if (fit) return *fit;
      std::vector<double> x;
      for (std::size_t k = 0; k <= L + R; ++k) {
        x.push_back((static_cast<double>(k) - static_cast<double>(L)) / static_cast<double>(side));
      }
      fit = fit_weights(x, cols_);
      return *fit;
    }
    scratch_ = fit_weights(offsets(s_, i, L, R, h), cols_);
    return scratch_;
  }

 private:
  const Samples& s_;
  int cols_;
  const std::vector<std::size_t>& bad_;  // prefix count of non-uniform steps
  // The uniform windows' weights by (L, R), each side at most kBreakWindow.
  std::vector<std::optional<WindowFit>> cache_ =
      std::vector<std::optional<WindowFit>>((kBreakWindow + 1) * (kBreakWindow + 1));
  WindowFit scratch_;
};

// Positions by axis, contiguous, so that the window sums vectorise.
struct Axes {
  explicit Axes(const Samples& s) {
    for (std::vector<double>& v : xyz) v.reserve(s.size());
    for (const Sample& x : s) {
      for (int a = 0; a < 3; ++a) xyz[a].push_back(x.p[a]);
    }
  }
  std::vector<double> xyz[3];
};

// Coefficient `row` of the window fit, W.row(row) * positions.
Eigen::Vector3d coefficient(const WindowFit& f, Eigen::Index row, const Axes& p, std::size_t i,
                            std::size_t L, std::size_t R) {
  const double* w = f.W.row(row).data();
  Eigen::Vector3d c;
  for (int a = 0; a < 3; ++a) {
    const double* x = p.xyz[a].data() + (i - L);
    double sum = 0.0;
    for (std::size_t k = 0; k <= L + R; ++k) sum += w[k] * x[k];
    c[a] = sum;
  }
  return c;
}

// Per sample the jump model's x+ coefficient and the speed model's slope,
// with their variance factors and the window scale h.
struct WindowCoefficients {
  Eigen::Vector3d jump = Eigen::Vector3d::Zero(), slope = Eigen::Vector3d::Zero();
  double jump_var = 0.0, slope_var = 0.0, h = 1.0;
};

// Samples whose coefficients are summed together (one SIMD column each).
constexpr std::size_t kBlock = 4;
using Block = Eigen::Array<double, kBlock, 1>;

// The jump coefficient (fj) and the slope (fs), as coefficient() sums them,
// of samples i .. i + kBlock - 1, all of whose windows have the shape L, R
// of both fits.
void coefficients(const WindowFit& fj, const WindowFit& fs, const Axes& p, std::size_t i,
                  std::size_t L, std::size_t R, WindowCoefficients* out) {
  const double* wj = fj.W.row(3).data();
  const double* ws = fs.W.row(1).data();
  const double* x = p.xyz[0].data() + (i - L);
  const double* y = p.xyz[1].data() + (i - L);
  const double* z = p.xyz[2].data() + (i - L);
  Block jx = Block::Zero(), jy = Block::Zero(), jz = Block::Zero();
  Block sx = Block::Zero(), sy = Block::Zero(), sz = Block::Zero();
  for (std::size_t k = 0; k <= L + R; ++k) {
    const Block px = Eigen::Map<const Block>(x + k), py = Eigen::Map<const Block>(y + k),
                pz = Eigen::Map<const Block>(z + k);
    jx += wj[k] * px;
    jy += wj[k] * py;
    jz += wj[k] * pz;
    sx += ws[k] * px;
    sy += ws[k] * py;
    sz += ws[k] * pz;
  }
  for (std::size_t b = 0; b < kBlock; ++b) {
    const auto r = static_cast<Eigen::Index>(b);
    out[b].jump = {jx(r), jy(r), jz(r)};
    out[b].slope = {sx(r), sy(r), sz(r)};
  }
}

// Calls f(i, c) in order of i with the coefficients c of every sample i with
// at least two neighbours in its window: the speed fit's, and the jump fit's
// for samples kMinSide .. n-1-kMinSide (n > 2 kMinSide; zero elsewhere).
template <class F>
void for_each_window(const Samples& s, F&& f) {
  const std::size_t n = s.size();
  const Axes p(s);
  const std::vector<std::size_t> bad = uneven_steps(s);
  Windows jumps(s, bad, kJumpCols), speeds(s, bad, kSpeedCols);
  const bool any_jump = n > 2 * kMinSide;
  for (std::size_t i = 0; i < n;) {
    const std::size_t L = std::min(kBreakWindow, i), R = std::min(kBreakWindow, n - 1 - i);
    if (L + R < 2) {
      ++i;
      continue;
    }
    const bool jump = any_jump && i >= kMinSide && i + kMinSide < n;
    double h = 1.0;
    const WindowFit& fs = speeds.at(i, L, R, h);
    // kBlock samples with the same full uniform window share the weights.
    const std::size_t e = i + kBlock - 1;
    if (L == kBreakWindow && e + kBreakWindow < n && speeds.uniform(i - L, e + R)) {
      const WindowFit& fj = jumps.at(i, L, R, h);
      WindowCoefficients block[kBlock];
      coefficients(fj, fs, p, i, L, R, block);
      for (std::size_t b = 0; b < kBlock; ++b) {
        WindowCoefficients& c = block[b];
        c.jump_var = fj.var(3);
        c.slope_var = fs.var(1);
        c.h = window_scale(s, i + b, L, R);
        f(i + b, c);
      }
      i += kBlock;
      continue;
    }
    WindowCoefficients c;
    c.slope = coefficient(fs, 1, p, i, L, R);
    c.slope_var = fs.var(1);
    c.h = h;
    if (jump) {
      const WindowFit& fj = jumps.at(i, L, R, h);
      c.jump = coefficient(fj, 3, p, i, L, R);
      c.jump_var = fj.var(3);
    }
    f(i, c);
    ++i;
  }
}

// The square root of the last variance factor asked for: the evenly spaced
// windows share theirs.
class SquareRoot {
 public:
  double of(double x) {
    if (x != x_) {
      x_ = x;
      root_ = std::sqrt(x);
    }
    return root_;
  }

 private:
  double x_ = 0.0, root_ = 0.0;
};

// Margins of the quick tests in squares, far wider than the rounding of
// the exact tests they stand in for (a few units in the last place).
constexpr double kBelow = 1.0 - 1e-9, kAbove = 1.0 + 1e-9;

struct Candidate {
  std::size_t index;
  double score;
  Eigen::Vector3d jump;
};

// Jumps from the window coefficients of samples kMinSide .. n-1-kMinSide, fed
// in order: of each run of candidates closer than kBreakWindow to the one
// before, the best.
class JumpFinder {
 public:
  JumpFinder(const Samples& s, const Params& p, double sigma) : s_(s), p_(p), sigma_(sigma) {}

  void add(std::size_t i, const WindowCoefficients& w) {
    if (i < kMinSide || i + kMinSide >= s_.size()) return;
    if (!run_.empty() && i > run_.back().index + kBreakWindow) close_run();
    const Eigen::Vector3d& c = w.jump;
    const double se = sigma_ * root_.of(w.jump_var);
    // Far below break_sigma standard errors (most samples): no candidate,
    // whatever the rounding of the exact test below.
    const double least = p_.break_sigma * se;
    if (c.squaredNorm() < kBelow * least * least) return;
    const double score = c.norm() / se;
    const Eigen::Vector3d jump = c / w.h;
    if (score > p_.break_sigma && jump.norm() > p_.break_jump_mm_s)
      run_.push_back({i, score, jump});
  }

  std::vector<Break> finish() {
    close_run();
    return std::move(out_);
  }

 private:
  void close_run() {
    if (run_.empty()) return;
    const auto best = std::max_element(
        run_.begin(), run_.end(), [](const auto& a, const auto& b) { return a.score < b.score; });
    Break b;
    b.index = best->index;
    b.t = s_[best->index].t;
    b.kind = BreakKind::Jump;
    b.score = best->score;
    b.jump = best->jump;
    out_.push_back(b);
    run_.clear();
  }

  const Samples& s_;
  const Params& p_;
  double sigma_;
  SquareRoot root_;
  std::vector<Candidate> run_;
  std::vector<Break> out_;
};

// Stops and goes from the speed fits fed in order: a run of samples slower
// than break_stop_mm_s (or their noise) lasting break_stop_s (none when
// break_stop_mm_s is 0).
class StopFinder {
 public:
  StopFinder(const Samples& s, const Params& p, double sigma)
      : s_(s), p_(p), sigma_(sigma), slow_(s.size(), false) {}

  void add(std::size_t i, const WindowCoefficients& w) {
    const double h = w.h;
    // Far faster than both limits (most samples of a motion): not slow,
    // whatever the rounding of the exact test below.
    const double noise_h = 3.0 * std::sqrt(3.0) * sigma_ * root_.of(w.slope_var);
    const double most = std::max(p_.break_stop_mm_s * h, noise_h);
    const double s2 = w.slope.squaredNorm();
    if (s2 > kAbove * most * most) {
      slow_[i] = false;
      return;
    }
    const double speed = std::sqrt(s2) / h;
    slow_[i] = speed < std::max(p_.break_stop_mm_s, noise_h / h);
  }

  std::vector<Break> finish() const {
    std::vector<Break> out;
    if (!(p_.break_stop_mm_s > 0.0)) return out;
    const std::size_t n = s_.size();
    std::size_t i = 0;
    while (i < n) {
      if (!slow_[i]) {
        ++i;
        continue;
      }
      std::size_t e = i;
      while (e + 1 < n && slow_[e + 1]) ++e;
      if (s_[e].t - s_[i].t >= p_.break_stop_s) {
        if (i > 0) out.push_back({i, s_[i].t, BreakKind::Stop});
        if (e + 1 < n) out.push_back({e, s_[e].t, BreakKind::Go});
      }
      i = e + 1;
    }
    return out;
  }

 private:
  const Samples& s_;
  const Params& p_;
  double sigma_;
  SquareRoot root_;
  std::vector<bool> slow_;
};

// Whether piece j (between breaks j-1 and j) is a rest: from a Stop (or
// the take's start) to a Go (or the take's end).
bool is_rest(const std::vector<Break>& breaks, std::size_t j) {
  if (breaks.empty()) return false;
  const bool first =
      j == 0 ? breaks.front().kind == BreakKind::Go : breaks[j - 1].kind == BreakKind::Stop;
  const bool last =
      j == breaks.size() ? breaks.back().kind == BreakKind::Stop : breaks[j].kind == BreakKind::Go;
  return first && last;
}

// Piece boundaries: 0, the break indices, n - 1.
std::vector<std::size_t> bounds(std::size_t n, const std::vector<Break>& breaks) {
  std::vector<std::size_t> b{0};
  for (const Break& x : breaks) b.push_back(x.index);
  b.push_back(n - 1);
  return b;
}

std::string section_name(const Section& s) {
  return format_double(s.start) + ":" + format_double(s.end) + ":" + std::to_string(s.degree);
}

std::size_t samples_in(const Samples& s, double start, double end) {
  return static_cast<std::size_t>(std::count_if(
      s.begin(), s.end(), [&](const Sample& x) { return x.t >= start && x.t <= end; }));
}

// Position and velocity at time t of the quadratic (line for two samples)
// fitted by least squares to samples first..last.
struct SideFit {
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
};

SideFit side_fit(const Samples& s, std::size_t first, std::size_t last, double t) {
  SideFit out;
  const std::size_t m = last - first + 1;
  if (m == 1) {
    out.p = s[first].p;
    return out;
  }
  const int cols = m >= 3 ? 3 : 2;
  const double h = std::max(std::abs(s[first].t - t), std::abs(s[last].t - t));
  Eigen::MatrixXd X(static_cast<Eigen::Index>(m), cols), Y(static_cast<Eigen::Index>(m), 3);
  for (std::size_t k = 0; k < m; ++k) {
    const double x = (s[first + k].t - t) / h;
    const auto r = static_cast<Eigen::Index>(k);
    X(r, 0) = 1.0;
    X(r, 1) = x;
    if (cols == 3) X(r, 2) = x * x;
    Y.row(r) = s[first + k].p.transpose();
  }
  const Eigen::MatrixXd c = X.colPivHouseholderQr().solve(Y);
  out.p = c.row(0).transpose();
  out.v = c.row(1).transpose() / h;
  return out;
}

}  // namespace

const char* to_string(BreakKind k) {
  switch (k) {
    case BreakKind::Jump: return "jump";
    case BreakKind::Stop: return "stop";
    case BreakKind::Go: return "go";
  }
  return "jump";
}

std::vector<Break> detect_breaks(const Samples& s, const Params& p) {
  return detect_breaks(s, p, estimate_noise_mm(s));
}

std::vector<Break> detect_breaks(const Samples& s, const Params& p, double noise_mm) {
  const std::size_t n = s.size();
  if (n < 3) return {};
  const double sigma = std::max(noise_mm, 1e-6);
  JumpFinder jumps(s, p, sigma);
  StopFinder stops(s, p, sigma);
  for_each_window(s, [&](std::size_t i, const WindowCoefficients& c) {
    jumps.add(i, c);
    stops.add(i, c);
  });
  std::vector<Break> all = jumps.finish();
  const std::vector<Break> rests = stops.finish();
  all.insert(all.end(), rests.begin(), rests.end());
  std::sort(all.begin(), all.end(),
            [](const Break& a, const Break& b) { return a.index < b.index; });
  std::vector<Break> out;
  for (const Break& b : all) {
    if (b.index == 0 || b.index + 1 >= n) continue;
    if (b.kind == BreakKind::Jump && (b.index < 2 || b.index + 2 >= n)) continue;
    if (!out.empty() && b.index < out.back().index + kMinGap) {
      if (b.kind == BreakKind::Jump && out.back().kind != BreakKind::Jump) out.back() = b;
      continue;
    }
    out.push_back(b);
  }
  return out;
}

std::vector<SectionFit> smooth_between_breaks(Samples& s, std::vector<Break>& breaks,
                                              const std::vector<Section>& sections,
                                              double section_length_s, int section_degree,
                                              const SmoothingOptions& opt,
                                              std::vector<std::string>& warnings) {
  std::vector<SectionFit> fits;
  if (s.empty()) return fits;
  const std::vector<std::size_t> b = bounds(s.size(), breaks);
  const std::size_t nb = breaks.size();
  auto is_jump = [&](std::size_t k) { return breaks[k].kind == BreakKind::Jump; };
  Sample left_end;  // the previous piece's fitted last sample
  for (std::size_t j = 0; j + 1 < b.size(); ++j) {
    // A jump's sample is on one of the two branches, unknown which: it is
    // fitted by neither piece (and placed afterwards); a stop's or go's
    // sample is shared.
    const std::size_t lo = j > 0 && is_jump(j - 1) ? b[j] + 1 : b[j];
    const std::size_t hi = j < nb && is_jump(j) ? b[j + 1] - 1 : b[j + 1];
    Samples piece(s.begin() + static_cast<std::ptrdiff_t>(lo),
                  s.begin() + static_cast<std::ptrdiff_t>(hi + 1));
    const double t0 = piece.front().t, t1 = piece.back().t;
    std::vector<Section> secs;
    if (is_rest(breaks, j)) {
      // At rest: the hand may drift, slower than the stop speed; a line.
      if (!sections.empty() || section_length_s > 0.0) secs.push_back({t0, t1, 1});
    } else if (!sections.empty()) {
      for (const Section& sec : sections) {
        Section c{std::max(sec.start, t0), std::min(sec.end, t1), sec.degree};
        if (!(c.end > c.start)) continue;
        const std::size_t count = samples_in(piece, c.start, c.end);
        if (count < 2) continue;
        if (static_cast<std::size_t>(c.degree) + 1 > count) {
          c.degree = static_cast<int>(count) - 1;
          warnings.push_back("section " + section_name(sec) +
                             " cut at velocity breaks: " + format_double(c.start) + ":" +
                             format_double(c.end) + " holds " + std::to_string(count) +
                             " samples, smoothed with degree " + std::to_string(c.degree));
        }
        secs.push_back(c);
      }
    } else if (section_length_s > 0.0) {
      const int deg = std::min(section_degree, static_cast<int>(piece.size()) - 1);
      secs = auto_sections(piece, section_length_s, deg);
    }
    std::vector<SectionFit> f = smooth(piece, secs, opt);
    for (SectionFit& x : f) x.first += lo;
    fits.insert(fits.end(), f.begin(), f.end());
    if (j > 0 && !is_jump(j - 1)) {
      Break& br = breaks[j - 1];
      br.v_in = left_end.v;
      br.v_out = piece.front().v;
      piece.front().p = 0.5 * (left_end.p + piece.front().p);
      piece.front().q = left_end.q.slerp(0.5, piece.front().q).normalized();
    }
    left_end = piece.back();
    std::copy(piece.begin(), piece.end(), s.begin() + static_cast<std::ptrdiff_t>(lo));
  }
  // Each jump's sample: arriving and leaving velocity from the two sides'
  // fits carried to its time; its position from the side it lies on.
  for (std::size_t k = 0; k < nb; ++k) {
    if (!is_jump(k)) continue;
    const std::size_t i = breaks[k].index;
    const std::size_t first = std::max(b[k] + (k > 0 && is_jump(k - 1) ? 1 : 0),
                                       i >= kBreakWindow ? i - kBreakWindow : 0);
    const std::size_t last =
        std::min(b[k + 2] - (k + 1 < nb && is_jump(k + 1) ? 1 : 0), i + kBreakWindow);
    const SideFit L = side_fit(s, first, i - 1, s[i].t);
    const SideFit R = side_fit(s, i + 1, last, s[i].t);
    breaks[k].v_in = L.v;
    breaks[k].v_out = R.v;
    const bool left = (s[i].p - L.p).squaredNorm() <= (s[i].p - R.p).squaredNorm();
    s[i].p = left ? L.p : R.p;
    s[i].v = R.v;
    s[i].q = s[i - 1].q.slerp(0.5, s[i + 1].q).normalized();
  }
  return fits;
}

SectionLengthChoice choose_section_length(const Samples& s, const std::vector<Break>& breaks,
                                          int degree, int joint_continuity) {
  if (breaks.empty()) return choose_section_length(s, degree, joint_continuity);
  std::vector<Break> local;
  std::vector<std::string> warnings;
  return choose_section_length(s, degree, [&](Samples& w, std::size_t first, double length) {
    // The window's breaks, away from its ends (as detect_breaks keeps them).
    local.clear();
    for (const Break& b : breaks) {
      if (b.index < first + 2 || b.index + 3 > first + w.size()) continue;
      local.push_back(b);
      local.back().index -= first;
    }
    warnings.clear();
    return smooth_between_breaks(w, local, {}, length, degree,
                                 SmoothingOptions{joint_continuity, false}, warnings);
  });
}

Keyframes keyframes_between_breaks(const Samples& s, const std::vector<Break>& breaks,
                                   const Params& p) {
  if (s.empty()) return {};
  const std::vector<std::size_t> b = bounds(s.size(), breaks);
  Keyframes out;
  for (std::size_t j = 0; j + 1 < b.size(); ++j) {
    const std::size_t a = b[j], e = b[j + 1];
    Samples piece(s.begin() + static_cast<std::ptrdiff_t>(a),
                  s.begin() + static_cast<std::ptrdiff_t>(e + 1));
    if (j < breaks.size()) piece.back().v = breaks[j].v_in;
    // A rest (from a Stop to a Go) has no turns to keep, only noise: its
    // ends and what the error bound adds.
    const bool rest = is_rest(breaks, j);
    Keyframes k;
    if (rest) {
      k.push_back({piece.front(), 0, KeyframeReason::First, std::nullopt});
      k.push_back({piece.back(), piece.size() - 1, KeyframeReason::Last, std::nullopt});
      const ErrorBound bound{p.tolerance_mm, p.angle_tolerance_deg};
      refine_keyframes(piece, k, bound);
      prune_keyframes(piece, k, bound);
    } else {
      k = extract_keyframes(piece, p);
    }
    for (Keyframe& x : k) x.index += a;
    if (j > 0) {
      k.front().reason = KeyframeReason::Break;
      k.front().v_in = out.back().s.v;  // as the previous piece arrives
      out.pop_back();                   // the previous piece's last keyframe is this break
    }
    out.insert(out.end(), k.begin(), k.end());
  }
  return out;
}

}  // namespace wandrec::pipeline
