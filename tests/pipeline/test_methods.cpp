// SPDX-License-Identifier: MIT
// The methods side by side (docs/pipeline.md, "Methods compared"): the
// paper's method, the default (auto) method and a corner-preserving
// Schneider fitter (schneider.hpp) as the yardstick, on the paper's three
// experiments, a bounce, a hand-drawn square, a circle and a spinning wand
// (closed-form truth), and the TUM freiburg1_xyz and freiburg2_desk
// trajectories with their motion-capture ground truth. Prints one table row
// per case and method; asserts in every row what the method guarantees
// whatever the data (see Methods.Table), not the numbers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <functional>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "break_cases.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/metrics.hpp"
#include "pipeline/orientation.hpp"
#include "pipeline/process.hpp"
#include "schneider.hpp"
#include "spin_case.hpp"
#include "synth.hpp"
#include "tests/support/skip.hpp"
#include "tum.hpp"

using namespace wandrec::pipeline;
using std::numbers::pi;

namespace {

constexpr double kDeg = 180.0 / pi;

// The truth at a time of the input's clock: a position, and an orientation
// where the case has one.
struct Pose {
  Eigen::Vector3d p;
  std::optional<Eigen::Quaterniond> q;
};
using TruthFn = std::function<std::optional<Pose>(double)>;

struct Case {
  std::string name;
  Samples input;
  Params paper;  // the paper's method with the case's R_D and sections
  TruthFn truth;
  bool orientation = false;  // the truth has an orientation worth comparing
  bool align = false;        // compare after a rigid fit (an estimate in its own frame)
};

// A trajectory compared with the truth: times (input clock), positions and
// orientations in world coordinates.
struct Track {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Quaterniond> q;
};

struct Errors {
  ErrorStats mm, deg;
};

// Errors of `a` against the truth, after the rigid transform T.
Errors errors(const Track& a, const Case& c, const Eigen::Isometry3d& T) {
  std::vector<Eigen::Vector3d> x, y;
  double sq = 0, worst = 0;
  const Eigen::Quaterniond R(T.rotation());
  for (std::size_t i = 0; i < a.t.size(); ++i) {
    const std::optional<Pose> g = c.truth(a.t[i]);
    x.push_back(T * a.p[i]);
    y.push_back(g->p);
    if (c.orientation) {
      const double e = angle_between(R * a.q[i], *g->q) * kDeg;
      sq += e * e;
      worst = std::max(worst, e);
    }
  }
  Errors e;
  e.mm = point_error(x, y);
  if (c.orientation) {
    e.deg.rms = std::sqrt(sq / static_cast<double>(a.t.size()));
    e.deg.max = worst;
    e.deg.count = a.t.size();
  }
  return e;
}

// The rigid fit of a track to the truth where the case asks for one.
Eigen::Isometry3d alignment(const Track& a, const Case& c) {
  if (!c.align) return Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> y;
  for (double t : a.t) y.push_back(c.truth(t)->p);
  return rigid_fit(a.p, y);
}

struct Row {
  std::size_t keyframes = 0;
  Errors vs_truth;         // the reproduction
  Errors fitted_vs_truth;  // what was fitted (the optimised samples), same transform
  Errors vs_fitted;        // the reproduction against what was fitted
  double ms = 0;
};

// The curve of a result and its optimised samples at the optimised samples'
// times where the truth is known.
void tracks(const Result& r, const Case& c, Track& curve, Track& fitted) {
  const Eigen::Vector3d o = r.relative ? r.origin : Eigen::Vector3d::Zero();
  for (const Sample& s : r.optimized) {
    const double t = s.t + r.start_time_s;
    if (!c.truth(t)) continue;
    const CurvePoint k = evaluate(r.keyframes, s.t);
    curve.t.push_back(t);
    curve.p.push_back(k.p + o);
    curve.q.push_back(k.q);
    fitted.t.push_back(t);
    fitted.p.push_back(s.p + o);
    fitted.q.push_back(s.q);
  }
}

Row row_of(const Track& curve, const Track& fitted, const Case& c) {
  Row row;
  const Eigen::Isometry3d T = alignment(curve, c);
  row.vs_truth = errors(curve, c, T);
  row.fitted_vs_truth = errors(fitted, c, T);
  // The curve against the fitted samples, no transform.
  std::vector<Eigen::Vector3d> d;
  double sq = 0, worst = 0;
  for (std::size_t i = 0; i < curve.t.size(); ++i) {
    d.push_back(curve.p[i] - fitted.p[i]);
    const double e = angle_between(curve.q[i], fitted.q[i]) * kDeg;
    sq += e * e;
    worst = std::max(worst, e);
  }
  std::vector<Eigen::Vector3d> zero(d.size(), Eigen::Vector3d::Zero());
  row.vs_fitted.mm = point_error(d, zero);
  row.vs_fitted.deg.rms = std::sqrt(sq / static_cast<double>(std::max<std::size_t>(d.size(), 1)));
  row.vs_fitted.deg.max = worst;
  return row;
}

// CPU time of this thread (ms): the machine is shared, wall time is not
// the method's.
double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

Row run_pipeline(const Case& c, const Params& p, Result* out) {
  const double t0 = cpu_ms();
  Result r = process(c.input, p);
  const double ms = cpu_ms() - t0;
  Track curve, fitted;
  tracks(r, c, curve, fitted);
  Row row = row_of(curve, fitted, c);
  row.keyframes = r.keyframes.size();
  row.ms = ms;
  *out = std::move(r);
  return row;
}

Eigen::Vector3d bezier(const test::BezierPiece& b, double u) {
  const double a = 1 - u;
  return a * a * a * b.c[0] + 3 * a * a * u * b.c[1] + 3 * a * u * u * b.c[2] + u * u * u * b.c[3];
}

// The yardstick on the default method's optimised samples, split at its
// velocity breaks, at the default method's position bound; parameterised by
// time, so that its error is the pipeline's own measure. Positions only.
Row run_yardstick(const Case& c, const Result& r, double bound, double* own_max) {
  std::vector<std::size_t> corners;
  for (const Break& b : r.breaks) corners.push_back(b.index);
  const double t0 = cpu_ms();
  test::SchneiderFitter f(r.optimized, bound, test::Parameterisation::Time);
  const std::vector<test::BezierPiece> pieces = f.fit(corners);
  const double ms = cpu_ms() - t0;
  *own_max = f.max_error();
  const Eigen::Vector3d o = r.relative ? r.origin : Eigen::Vector3d::Zero();
  Track curve, fitted;
  for (const test::BezierPiece& b : pieces) {
    const double t0s = r.optimized[b.first].t, t1s = r.optimized[b.last].t;
    // Each piece's samples but its last (the next piece's first).
    const bool last_piece = &b == &pieces.back();
    for (std::size_t i = b.first; i < b.last + (last_piece ? 1 : 0); ++i) {
      const Sample& s = r.optimized[i];
      const double t = s.t + r.start_time_s;
      if (!c.truth(t)) continue;
      curve.t.push_back(t);
      curve.p.push_back(bezier(b, (s.t - t0s) / (t1s - t0s)) + o);
      curve.q.push_back(s.q);  // not fitted: no orientation error is claimed
      fitted.t.push_back(t);
      fitted.p.push_back(s.p + o);
      fitted.q.push_back(s.q);
    }
  }
  Case positions = c;
  positions.orientation = false;
  Row row = row_of(curve, fitted, positions);
  row.keyframes = test::keyframe_count(pieces);
  row.ms = ms;
  return row;
}

// --- the cases --------------------------------------------------------------

TruthFn closed_form(const test::Curve& f) {
  return [f](double t) { return std::optional<Pose>(Pose{f(t), std::nullopt}); };
}

Case experiment1() {
  const int n = 249;
  const double w = 5 * pi / (n - 1) * 30.0;
  auto f = [w](double t) { return Eigen::Vector3d(40 * w * t, 100 * std::sin(w * t), 0); };
  Case c{"exp. 1 sine", test::sample_curve(f, n, 1.0 / 30), paper_params(), closed_form(f)};
  c.paper.rd_mm_s = 1e6;
  return c;
}

Case experiment2() {
  const int n = 323;
  const double omega = 7 * 2 * pi / 60;
  auto f = [omega](double t) {
    return Eigen::Vector3d(115 * std::cos(omega * t), 115 * std::sin(omega * t), 0);
  };
  Samples in = test::sample_curve(f, n, 1.0 / 30);
  test::add_noise(in, 2.0, 2024);
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> mag(60, 120);
  for (std::size_t i = 17; i < 323; i += 39) {
    Eigen::Vector3d d(mag(rng), mag(rng) - 90, mag(rng) - 90);
    in[i].p += mag(rng) * d.normalized();
  }
  Case c{"exp. 2 circle, outliers", in, paper_params(), closed_form(f)};
  c.paper.rd_mm_s = 600;
  c.paper.section_length_s = in.back().t / 8;
  c.paper.section_degree = 3;
  return c;
}

Case experiment3() {
  const int n = 86;
  const double T = (n - 1) / 30.0;
  auto f = [T](double t) {
    const double s = 2 * pi * t / T;
    const double rad = 100 + 25 * std::sin(s), phi = 1.2 * std::cos(s);
    return Eigen::Vector3d(rad * std::cos(phi), rad * std::sin(phi), 0);
  };
  Samples in = test::sample_curve(f, n, 1.0 / 30);
  test::add_noise(in, 1.0, 86);
  Case c{"exp. 3 crescent", in, paper_params(), closed_form(f)};
  c.paper.rd_mm_s = 1000;
  c.paper.sections = {{0.0, 2.9, 15}};
  return c;
}

// The break cases with the paper's method given what its user would give:
// R_D above the motion, automatic sections of 0.5 s of degree 5.
Case break_case(const test::BreakCase& b) {
  Case c{b.name, b.samples(), paper_params(), closed_form(b.truth)};
  c.paper.rd_mm_s = 1e6;
  c.paper.section_length_s = 0.5;
  return c;
}

Case spin() {
  Case c{"spin 1.5 rev/s", test::spinning_wand(4.0, 1.5, 0.3, 7), paper_params(),
         [](double t) {
           return std::optional<Pose>(Pose{test::spin_path(t), test::spin_truth(t, 1.5)});
         },
         true};
  c.paper.rd_mm_s = 2000;
  c.paper.section_length_s = 1.0;
  return c;
}

// A TUM trajectory as input; the truth is the motion capture (interpolated
// within 50 ms gaps).
Case tum(const std::string& name, const Samples& input, const Samples& gt, bool align) {
  Case c{name,
         input,
         paper_params(),
         [gt](double t) -> std::optional<Pose> {
           auto p = test::truth_at(gt, t);
           auto q = test::truth_orientation_at(gt, t);
           if (!p || !q) return std::nullopt;
           return Pose{*p, *q};
         },
         true,
         align};
  // The TUM evaluation's recommended setting (docs/pipeline.md): R_D above
  // the hand-held camera's ~0.5 m/s, 1 s sections of degree 5.
  c.paper.rd_mm_s = 2000;
  c.paper.section_length_s = 1.0;
  return c;
}

void print(const Case& c, const char* method, const Row& r, bool orientation) {
  auto deg = [&](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f", v);
    return orientation ? std::string(b) : std::string("—");
  };
  std::printf("[methods] | %s | %s | %zu | %.2f | %.2f | %s | %s | %.1f |\n", c.name.c_str(),
              method, r.keyframes, r.vs_truth.mm.max, r.vs_truth.mm.rms,
              deg(r.vs_truth.deg.max).c_str(), deg(r.vs_truth.deg.rms).c_str(), r.ms);
}

// What holds whatever the data, for every method: the reproduction's error
// against the truth is at most its error against what it fitted plus the
// fitted samples' own error against the truth (triangle inequality, point
// by point, in mm and in degrees; for RMS by Minkowski's inequality).
void expect_triangle(const Row& r, bool orientation, const std::string& what) {
  const double eps = 1e-9;
  EXPECT_LE(r.vs_truth.mm.max, r.vs_fitted.mm.max + r.fitted_vs_truth.mm.max + eps) << what;
  EXPECT_LE(r.vs_truth.mm.rms, r.vs_fitted.mm.rms + r.fitted_vs_truth.mm.rms + eps) << what;
  if (orientation) {
    EXPECT_LE(r.vs_truth.deg.max, r.vs_fitted.deg.max + r.fitted_vs_truth.deg.max + eps) << what;
    EXPECT_LE(r.vs_truth.deg.rms, r.vs_fitted.deg.rms + r.fitted_vs_truth.deg.rms + eps) << what;
  }
}

}  // namespace

// One row per case and method. Asserted in every row:
//  - the triangle inequality above, which ties the printed error against the
//    truth to the error the method controls;
//  - default method: its error bound (0.5 mm, 0.5 degrees; 0.5 mm alone in
//    the row without the angle bound) holds against
//    its optimised samples, as report.json says and as measured here, so
//    against the truth it is at most the bound plus the smoothing's error;
//  - yardstick: its bound holds against the samples it fitted, measured
//    here at every sample;
//  - paper method: no bound is promised; what is asserted is that the curve
//    meets the keyframes it chose (Hermite interpolation).
TEST(Methods, Table) {
  std::vector<Case> cases = {experiment1(),
                             experiment2(),
                             experiment3(),
                             break_case(test::bouncing_ball()),
                             break_case(test::hand_square()),
                             break_case(test::circle()),
                             spin()};
  const std::filesystem::path dir = test::tum_dir();
  if (!dir.empty()) {
    const Samples est =
        parse_samples_csv(test::tum_to_csv(dir / "freiburg1_xyz-rgbdslam.txt"), "est");
    const Samples gt1 =
        parse_samples_csv(test::tum_to_csv(dir / "freiburg1_xyz-groundtruth.txt"), "gt");
    int repeated = 0;
    const Samples gt2 =
        parse_samples_csv(test::tum_to_csv(dir / "fr2_desk_groundtruth.txt", &repeated), "gt");
    EXPECT_EQ(repeated, 1);  // one stamp of the file repeats the one before
    EXPECT_EQ(gt2.size(), 20956u);
    cases.push_back(tum("fr1_xyz SLAM estimate", est, gt1, true));
    cases.push_back(tum("fr1_xyz motion capture", gt1, gt1, false));
    cases.push_back(tum("fr2_desk motion capture", gt2, gt2, false));
  }
  std::printf(
      "[methods] | case | method | keyframes | max mm | RMS mm | max deg | RMS deg | time ms |\n");
  const Params defaults;
  ASSERT_EQ(defaults.tolerance_mm, 0.5);
  ASSERT_EQ(defaults.angle_tolerance_deg, 0.5);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    Result paper, deflt;
    const Row rp = run_pipeline(c, c.paper, &paper);
    const Row ra = run_pipeline(c, defaults, &deflt);
    // The default method bounding positions only, as the yardstick does.
    Params positions = defaults;
    positions.angle_tolerance_deg = 0;
    Result deflt_p;
    const Row rap = run_pipeline(c, positions, &deflt_p);
    double own_max = 0;
    const Row ry = run_yardstick(c, deflt, defaults.tolerance_mm, &own_max);
    print(c, "paper", rp, c.orientation);
    print(c, "default", ra, c.orientation);
    print(c, "default, no angle bound", rap, c.orientation);
    print(c, "yardstick", ry, false);
    expect_triangle(rp, c.orientation, "paper");
    expect_triangle(ra, c.orientation, "default");
    expect_triangle(rap, c.orientation, "default, no angle bound");
    expect_triangle(ry, false, "yardstick");
    EXPECT_LE(rap.vs_fitted.mm.max, defaults.tolerance_mm + 1e-9);
    ASSERT_GT(ra.vs_truth.mm.count, 0.9 * static_cast<double>(c.input.size()));
    // The default method's bound.
    EXPECT_LE(deflt.metrics.vs_optimized.position_mm.max, defaults.tolerance_mm + 1e-9);
    EXPECT_LE(deflt.metrics.vs_optimized.orientation_deg.max, defaults.angle_tolerance_deg + 1e-9);
    EXPECT_LE(ra.vs_fitted.mm.max, defaults.tolerance_mm + 1e-9);
    EXPECT_LE(ra.vs_fitted.deg.max, defaults.angle_tolerance_deg + 1e-9);
    // The yardstick's bound, by its own count and by ours.
    EXPECT_LE(own_max, defaults.tolerance_mm);
    EXPECT_LE(ry.vs_fitted.mm.max, defaults.tolerance_mm + 1e-9);
    // The paper's curve meets its keyframes.
    for (const Keyframe& k : paper.keyframes) {
      EXPECT_LT((evaluate(paper.keyframes, k.s.t).p - k.s.p).norm(), 1e-9 * (1 + k.s.p.norm()));
    }
  }
  if (dir.empty()) {
    WANDREC_SKIP_UNLESS_CI(std::string("TUM data not found at ") + WANDREC_SOURCE_DIR +
                           "/../shared/data/tum (or $WANDREC_SHARED_DIR/data/tum): its rows "
                           "were left out");
  }
}
