// SPDX-License-Identifier: MIT
// Orientation through many turns: smoothing in local charts, the angular
// error bound, and the reproduction of a spinning wand against the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "pipeline/keyframes.hpp"
#include "pipeline/orientation.hpp"
#include "pipeline/orientation_smoothing.hpp"
#include "pipeline/process.hpp"
#include "pipeline/smoothing.hpp"
#include "spin_case.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;

namespace {
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

using test::spin_truth;
using test::spinning_wand;

struct AngleStats {
  double rms = 0, max = 0;
};

AngleStats angle_vs_truth(const Samples& s, double rev_s) {
  AngleStats a;
  for (const Sample& x : s) {
    const double e = angle_between(x.q, spin_truth(x.t, rev_s)) / kDeg;
    a.rms += e * e;
    a.max = std::max(a.max, e);
  }
  a.rms = std::sqrt(a.rms / static_cast<double>(s.size()));
  return a;
}

// Outlier gate open for the helix, automatic sections; bounds 0 = off.
Params spin_params(double section_s, int degree, double tolerance_mm, double angle_deg) {
  Params p;
  p.rd_mm_s = 2000;
  p.section_length_s = section_s;
  p.section_degree = degree;
  p.tolerance_mm = tolerance_mm;
  p.angle_tolerance_deg = angle_deg;
  return p;
}

double widest_keyframe_pair_deg(const Keyframes& k) {
  double m = 0;
  for (std::size_t j = 1; j < k.size(); ++j) {
    m = std::max(m, angle_between(k[j - 1].s.q, k[j].s.q) / kDeg);
  }
  return m;
}
}  // namespace

TEST(Turns, SmoothingFollowsThreeTurnsInOneSection) {
  // 3 turns within one degree-5 section; one chart for the section would wrap.
  Samples s = spinning_wand(2.0, 1.5, 0.3, 3);
  const AngleStats before = angle_vs_truth(s, 1.5);
  const std::vector<SectionFit> fits = smooth(s, {{0.0, 2.0, 5}});
  const AngleStats after = angle_vs_truth(s, 1.5);
  ASSERT_EQ(fits.size(), 1u);
  EXPECT_EQ(fits[0].orientation_unsmoothed, 0u);
  EXPECT_NEAR(before.rms, 0.3, 0.05);  // the noise as made
  EXPECT_LT(after.rms, 0.5 * before.rms);
  EXPECT_LT(after.max, 0.6);
  for (const Sample& x : s) EXPECT_NEAR(x.q.norm(), 1.0, 1e-12);
  std::cout << "three turns: noise rms " << before.rms << " deg, smoothed vs truth rms "
            << after.rms << " max " << after.max << " deg\n";
}

TEST(Turns, JoinedSectionsBlendWithoutAStep) {
  // Noise-free spin over joined sections: what is left is the fits' own bias
  // (a third of the 0.3 deg noise of the other cases at most), with no step
  // at the joints: each step between neighbours stays the spin's own.
  Samples s = spinning_wand(4.0, 1.5, 0.0, 1);
  smooth(s, auto_sections(s, 1.0, 5));
  const AngleStats e = angle_vs_truth(s, 1.5);
  EXPECT_LT(e.max, 0.1);
  const double step = 360.0 * 1.5 / 60.0;  // 9 degrees per sample
  for (std::size_t i = 1; i < s.size(); ++i) {
    EXPECT_NEAR(angle_between(s[i - 1].q, s[i].q) / kDeg, step, 0.2) << i;
  }
}

TEST(Turns, SpinningWandIsReproducedWithinTheAngleBound) {
  // 1.5 rev/s for 4 s at 60 Hz with 0.3 deg noise. The bound holds against
  // the optimised samples exactly; against the truth the reproduction can
  // only add the smoothing error (below the noise) to it. Measured: 43
  // keyframes, optimised vs truth 0.14 deg rms / 0.28 max, reproduction vs
  // truth 0.20 rms / 0.56 max.
  const Samples in = spinning_wand(4.0, 1.5, 0.3, 7);
  const Result r = process(in, spin_params(1.0, 5, 0.5, 0.5));
  EXPECT_LE(r.metrics.vs_optimized.orientation_deg.max, 0.5 + 1e-9);
  EXPECT_LE(r.metrics.vs_optimized.position_mm.max, 0.5 + 1e-9);
  const AngleStats opt = angle_vs_truth(r.optimized, 1.5);
  const AngleStats rep = angle_vs_truth(r.reproduced, 1.5);
  EXPECT_LT(opt.rms, 0.15);
  EXPECT_LT(rep.rms, 0.5 + 0.3);  // tolerance + noise
  EXPECT_LT(rep.max, 0.5 + opt.max + 1e-6);
  // Slerp follows the recorded turn only while neighbouring keyframes are
  // less than half a turn apart; the rotation rule keeps them within a quarter.
  EXPECT_LE(widest_keyframe_pair_deg(r.keyframes), kMaxKeyframeRotationDeg);
  std::cout << "spin: " << r.keyframes.size() << " keyframes for " << in.size()
            << " samples; optimised vs truth rms " << opt.rms << " max " << opt.max
            << " deg; reproduction vs truth rms " << rep.rms << " max " << rep.max << " deg\n";
}

TEST(Turns, AngleBoundAddsKeyframesWherePositionAloneDoesNot) {
  // A wand turning in place on a straight line: the position needs two
  // keyframes, the orientation many.
  Samples s =
      test::sample_curve([](double t) { return Eigen::Vector3d(50 * t, 0, 0); }, 121, 1.0 / 60.0);
  for (Sample& x : s) {
    x.q = Eigen::Quaterniond(Eigen::AngleAxisd(kPi * x.t * x.t, Eigen::Vector3d::UnitY()));
  }
  Params p = paper_params();  // no angle bound yet
  p.rd_mm_s = 1e6;
  p.tolerance_mm = 0.5;
  // Without the angle bound only the rotation rule adds keyframes: pi t^2
  // rad is 720 deg in 2 s, at least 8 quarter turns, and slerp at a steady
  // rate between them misses the accelerating turn by degrees.
  Result r = process(s, p);
  EXPECT_GE(r.keyframes.size(), 9u);
  EXPECT_LE(widest_keyframe_pair_deg(r.keyframes), kMaxKeyframeRotationDeg);
  EXPECT_GT(r.metrics.vs_optimized.orientation_deg.max, 5.0);
  p.angle_tolerance_deg = 1.0;
  r = process(s, p);
  EXPECT_GT(r.keyframes.size(), 10u);
  EXPECT_LE(r.metrics.vs_optimized.orientation_deg.max, 1.0 + 1e-9);
  EXPECT_LE(r.metrics.vs_optimized.position_mm.max, 0.5 + 1e-9);
}

TEST(Turns, SpinIsFollowedWithoutAnAngleBound) {
  // The same spin with no angle bound: the rotation rule alone keeps
  // neighbouring keyframes within a quarter turn, so slerp turns the
  // recorded way round; what remains is slerp's error over up to 90 degrees
  // of a turn whose axis nods. Measured: 27 keyframes, reproduction vs truth
  // 0.47 deg rms, 1.03 deg max (keyframes from the path alone: ~100 deg rms).
  const Samples in = spinning_wand(4.0, 1.5, 0.3, 7);
  const Result r = process(in, spin_params(1.0, 5, 0.0, 0.0));
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_LE(widest_keyframe_pair_deg(r.keyframes), kMaxKeyframeRotationDeg);
  std::size_t rotation = 0;
  for (const Keyframe& k : r.keyframes) rotation += k.reason == KeyframeReason::Rotation;
  EXPECT_GE(rotation, 20u);  // 2160 degrees of spin: at least 24 quarter turns
  const AngleStats rep = angle_vs_truth(r.reproduced, 1.5);
  EXPECT_LT(rep.rms, 1.0);
  EXPECT_LT(rep.max, 2.0);
  std::cout << "spin, no angle bound: " << r.keyframes.size() << " keyframes (" << rotation
            << " rotation); reproduction vs truth rms " << rep.rms << " max " << rep.max
            << " deg; vs optimised rms " << r.metrics.vs_optimized.orientation_deg.rms << " max "
            << r.metrics.vs_optimized.orientation_deg.max << "\n";
}

TEST(Turns, FastSpinOfSixTurnsPerSection) {
  // 3 rev/s for 8 s (18 degrees per sample), 2 s sections of degree 7: six
  // turns within every section. Smoothing stays within the noise of the
  // truth and the reproduction within the angle bound of the optimised
  // samples. Measured (noise 0.31 deg rms): 117 keyframes for 481 samples,
  // optimised vs truth 0.18 deg rms / 0.41 max, reproduction vs truth 0.26
  // rms / 0.61 max, vs optimised 0.49 max.
  const Samples in = spinning_wand(8.0, 3.0, 0.3, 11);
  const Result r = process(in, spin_params(2.0, 7, 0.5, 0.5));
  EXPECT_TRUE(r.warnings.empty());
  const AngleStats raw = angle_vs_truth(in, 3.0);
  const AngleStats opt = angle_vs_truth(r.optimized, 3.0);
  const AngleStats rep = angle_vs_truth(r.reproduced, 3.0);
  EXPECT_LE(r.metrics.vs_optimized.orientation_deg.max, 0.5 + 1e-9);
  EXPECT_LT(widest_keyframe_pair_deg(r.keyframes), kMaxKeyframeRotationDeg);
  EXPECT_LT(opt.rms, 0.8 * raw.rms);
  EXPECT_LT(opt.max, raw.max);
  EXPECT_LT(rep.rms, raw.rms);
  EXPECT_LT(rep.max, opt.max + 0.5 + 1e-6);  // triangle: smoothing error + bound
  std::cout << "fast spin: " << r.keyframes.size() << " keyframes for " << in.size()
            << " samples; noise rms " << raw.rms << " max " << raw.max
            << "; optimised vs truth rms " << opt.rms << " max " << opt.max
            << " deg; reproduction vs truth rms " << rep.rms << " max " << rep.max
            << " deg; vs optimised rms " << r.metrics.vs_optimized.orientation_deg.rms << " max "
            << r.metrics.vs_optimized.orientation_deg.max << "; vs input rms "
            << r.metrics.vs_input.orientation_deg.rms << " max "
            << r.metrics.vs_input.orientation_deg.max << "\n";
}

TEST(Turns, HalfTurnBetweenSamplesWarns) {
  // A still wand with one sample flipped by half a turn (a tracker's flip
  // ambiguity): two steps of 180 degrees, which no curve can tell from a
  // flip the other way round.
  Samples in =
      test::sample_curve([](double t) { return Eigen::Vector3d(50 * t, 0, 0); }, 61, 1.0 / 60.0);
  in[30].q = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitY());
  Params p;
  p.rd_mm_s = 1e6;
  const Result r = process(in, p);
  // And the automatic smoothing cannot fit the flip either: the section
  // holding it keeps its orientations as recorded, and says so.
  ASSERT_EQ(r.warnings.size(), 2u);
  EXPECT_NE(r.warnings[0].find("turns 180 deg between two samples at t = 0.5 s (2 steps"),
            std::string::npos)
      << r.warnings[0];
  EXPECT_NE(r.warnings[1].find("orientation turns too fast to smooth in section"),
            std::string::npos)
      << r.warnings[1];
  // Without smoothing only the flip is warned about.
  Params unsmoothed = p;
  unsmoothed.auto_smoothing = false;
  EXPECT_EQ(process(in, unsmoothed).warnings, std::vector<std::string>{r.warnings[0]});
  // Just within the limit (89 degrees per sample): no warning of a half
  // turn (smoothing off: so fast a turn is too fast to smooth, as below).
  for (std::size_t i = 0; i < in.size(); ++i) {
    in[i].q = Eigen::AngleAxisd(89.0 * kDeg * static_cast<double>(i), Eigen::Vector3d::UnitY());
  }
  EXPECT_TRUE(process(in, unsmoothed).warnings.empty());
}

TEST(Turns, TooFastToSmoothIsKeptAsRecordedAndWarned) {
  // 8 rev/s at 60 Hz: 48 degrees per sample, more than the local charts can
  // fit (120 degrees within 3 steps). The orientations stay as recorded, one
  // warning per 1 s section says so, and the rotation rule still keeps the
  // reproduction on the recorded turn: within the noise of the truth.
  const Samples in = spinning_wand(4.0, 8.0, 0.3, 5);
  const Result r = process(in, spin_params(1.0, 5, 0.0, 0.0));
  ASSERT_EQ(r.sections.size(), 4u);
  ASSERT_EQ(r.warnings.size(), 4u);
  for (const std::string& w : r.warnings) {
    EXPECT_NE(w.find("too fast to smooth"), std::string::npos) << w;
  }
  for (const SectionFit& f : r.sections) EXPECT_GT(f.orientation_unsmoothed, 0u);
  EXPECT_LE(widest_keyframe_pair_deg(r.keyframes), kMaxKeyframeRotationDeg);
  const AngleStats raw = angle_vs_truth(in, 8.0);
  const AngleStats rep = angle_vs_truth(r.reproduced, 8.0);
  EXPECT_LT(rep.rms, raw.rms + 0.05);
  EXPECT_LT(rep.max, 1.0);
  std::cout << "too fast to smooth: " << r.keyframes.size() << " keyframes for " << in.size()
            << " samples; noise rms " << raw.rms << " max " << raw.max
            << " deg; reproduction vs truth rms " << rep.rms << " max " << rep.max << " deg\n";
}

TEST(Turns, OnePieceIsTheLeastSquaresPolynomialInItsChart) {
  // A noisy 40 degree turn in one span, narrow enough for a single piece: the
  // smoothed orientations are c exp(sum c_k P_k(x)) with c the normalised sum
  // of the samples and c_k the Legendre least squares of their chart vectors,
  // at low degrees and at the highest one (where the chart curve cannot be
  // evaluated in powers of x without losing digits).
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3 * kDeg);
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, 3.0).normalized();
  constexpr std::size_t kN = 200;
  Samples in(kN);
  for (std::size_t i = 0; i < kN; ++i) {
    const double t = static_cast<double>(i) / 100.0;
    in[i].t = t;
    in[i].q = Eigen::Quaterniond(Eigen::AngleAxisd((20.0 * t - 20.0) * kDeg, axis)) *
              quaternion_exp({noise(rng), noise(rng), noise(rng)});
  }
  for (const int degree : {3, 5, 12, kMaxDegree}) {
    Samples out = in;
    const OrientationSpan span{0, kN, degree, false};
    const OrientationSmoothing o = smooth_orientations(out, {&span, 1});
    ASSERT_EQ(o.pieces, 1u);
    Eigen::Vector4d sum = Eigen::Vector4d::Zero();
    for (const Sample& x : in) {
      sum += x.q.coeffs().dot(in[kN / 2].q.coeffs()) < 0.0 ? Eigen::Vector4d(-x.q.coeffs())
                                                           : Eigen::Vector4d(x.q.coeffs());
    }
    const Eigen::Quaterniond c(sum.normalized());
    std::vector<double> x(kN);
    Eigen::MatrixX3d B(kN, 3);
    for (std::size_t i = 0; i < kN; ++i) {
      x[i] = (in[i].t - 0.5 * (in.front().t + in.back().t)) / (0.5 * (in.back().t - in.front().t));
      B.row(static_cast<Eigen::Index>(i)) = quaternion_log(c.conjugate() * in[i].q).transpose();
    }
    const LegendreFit f = reduce_legendre(x, B, degree);
    const Eigen::MatrixXd coef = f.R.triangularView<Eigen::Upper>().solve(f.y);
    std::vector<double> basis(static_cast<std::size_t>(degree + 1));
    double worst = 0.0;
    for (std::size_t i = 0; i < kN; ++i) {
      legendre_basis(x[i], degree, 0, basis.data());
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      for (int k = 0; k <= degree; ++k) {
        w += basis[static_cast<std::size_t>(k)] * coef.row(k).transpose();
      }
      const Eigen::Vector4d want = (c * quaternion_exp(w)).normalized().coeffs();
      const Eigen::Vector4d got = out[i].q.coeffs();
      worst = std::max(worst, std::min((got - want).norm(), (got + want).norm()));
    }
    EXPECT_LT(worst, 1e-12) << "degree " << degree << " worst " << worst;
  }
}
