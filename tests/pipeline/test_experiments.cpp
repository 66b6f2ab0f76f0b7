// SPDX-License-Identifier: MIT
// The paper's three experiments (method.md table) on synthetic data made here.
// Each test prints its keyframe count; docs/pipeline.md quotes them.
#include <gtest/gtest.h>

#include <iostream>
#include <numbers>

#include "pipeline/bezier.hpp"
#include "pipeline/process.hpp"
#include "synth.hpp"

using namespace wandrec::pipeline;
using std::numbers::pi;

namespace {
std::size_t count(const Keyframes& k, KeyframeReason r) {
  return static_cast<std::size_t>(
      std::count_if(k.begin(), k.end(), [&](const Keyframe& x) { return x.reason == r; }));
}
}  // namespace

// Exp. 1: noise-free sine in the XY plane, 249 points, R_K = 90 deg, no
// outlier removal or smoothing to speak of (R_D far above the speed).
// x = 40 theta, y = 100 sin theta (mm), theta = 5 pi k / 248, 30 Hz.
TEST(Experiment1, SineKeyframesAtEveryInflection) {
  const int n = 249;
  const double w = 5 * pi / (n - 1) * 30.0;  // d theta / dt
  auto truth = [&](double t) { return Eigen::Vector3d(40 * w * t, 100 * std::sin(w * t), 0); };
  auto truth_v = [&](double t) { return Eigen::Vector3d(40 * w, 100 * w * std::cos(w * t), 0); };
  const Samples in = test::sample_curve(truth, n, 1.0 / 30);
  Params p = paper_params();
  p.rd_mm_s = 1e6;
  const Result r = process(in, p);
  const Keyframes& k = r.keyframes;
  std::cout << "[exp1] input " << n << " keyframes " << k.size() << " (inflection "
            << count(k, KeyframeReason::Inflection) << ", angle " << count(k, KeyframeReason::Angle)
            << ")\n";
  // Every interior zero of y'' (theta = m pi, m = 1..4) has an inflection
  // keyframe within one sample spacing, and there are no others.
  const double dth = 5 * pi / (n - 1);
  ASSERT_EQ(count(k, KeyframeReason::Inflection), 4u);
  std::size_t m = 1;
  for (const Keyframe& x : k) {
    if (x.reason != KeyframeReason::Inflection) continue;
    EXPECT_LE(std::abs(w * x.s.t - m * pi), dth) << "inflection " << m;
    ++m;
  }
  // Between inflections the direction turns by 2 atan(2.5) = 136 deg > 90,
  // so each of the 5 half-waves holds exactly one angle keyframe:
  // 1 + 4 + 5 + 1 = 11, the paper's count.
  EXPECT_EQ(count(k, KeyframeReason::Angle), 5u);
  EXPECT_EQ(k.size(), 11u);
  // Reproduction error bound per segment, cubic Hermite theory:
  //   |e| <= T^4/384 max|p''''| + 4/27 T (|dV0| + |dV1|),
  // where dV is the eq. 1 (chord) velocity's error at the keyframe and
  // u(1-u)^2 <= 4/27 bounds the Hermite velocity basis.
  for (std::size_t j = 0; j + 1 < k.size(); ++j) {
    const double T = k[j + 1].s.t - k[j].s.t;
    const double m4 = 100 * std::pow(w, 4);
    const double dv =
        (k[j].s.v - truth_v(k[j].s.t)).norm() + (k[j + 1].s.v - truth_v(k[j + 1].s.t)).norm();
    const double bound = std::pow(T, 4) / 384 * m4 + 4.0 / 27 * T * dv;
    double worst = 0;
    for (const Sample& s : r.input) {
      if (s.t < k[j].s.t || s.t > k[j + 1].s.t) continue;
      worst = std::max(worst, (evaluate(k, s.t).p + r.origin - truth(s.t)).norm());
    }
    EXPECT_LE(worst, bound) << "segment " << j;
    EXPECT_LT(bound, 4.0);  // a few mm on a 100 mm amplitude
  }
  std::cout << "[exp1] error vs input rms " << r.metrics.vs_input.position_mm.rms << " max "
            << r.metrics.vs_input.position_mm.max << " mm\n";
}

// Exp. 2: circle of radius 115 mm at 7 rev/min, 323 samples at 30 Hz,
// Gaussian noise sigma = 2 mm per axis, 8 injected outliers of 60..120 mm.
// R_D: a good step is at most v dt + |n_i - n_j| ~ 2.8 + 14 mm (4.9 sigma
// sqrt 2, 3-D) = 17 mm -> 500 mm/s; R_D = 600 mm/s. An outlier is >= 60 -
// 17 = 43 mm from its kept neighbour, > 600 mm/s * 2 dt.
// Smoothing: 8 joined cubic sections (56 degrees of arc each).
TEST(Experiment2, CircleOutliersRemovedAndNoiseSmoothed) {
  const int n = 323;
  const double omega = 7 * 2 * pi / 60;
  auto truth = [&](double t) {
    return Eigen::Vector3d(115 * std::cos(omega * t), 115 * std::sin(omega * t), 0);
  };
  Samples in = test::sample_curve(truth, n, 1.0 / 30);
  test::add_noise(in, 2.0, 2024);
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> mag(60, 120);
  std::vector<std::size_t> injected;
  for (std::size_t i = 17; i < 323; i += 39) {
    Eigen::Vector3d d(mag(rng), mag(rng) - 90, mag(rng) - 90);
    in[i].p += mag(rng) * d.normalized();
    injected.push_back(i);
  }
  Params p = paper_params();
  p.rd_mm_s = 600;
  p.section_length_s = in.back().t / 8;
  p.section_degree = 3;
  const Result r = process(in, p);
  EXPECT_EQ(r.outlier_indices, injected);  // all removed, no good point removed
  ASSERT_EQ(r.sections.size(), 8u);
  double sq = 0, worst = 0, sq_noise = 0;
  for (const Sample& s : r.optimized) {
    const double e = (s.p + r.origin - truth(s.t)).norm();
    sq += e * e;
    worst = std::max(worst, e);
  }
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (std::find(injected.begin(), injected.end(), i) == injected.end()) {
      sq_noise += (in[i].p - truth(in[i].t)).squaredNorm();
    }
  }
  const double rms = std::sqrt(sq / r.optimized.size());
  const double rms_noise = std::sqrt(sq_noise / r.optimized.size());
  // 11 spline parameters per axis over 315 points: sqrt(11/315) sigma per
  // axis = 0.37 mm, 0.65 mm in 3-D, against 3.5 mm of input noise.
  EXPECT_LT(rms, 1.0);
  EXPECT_LT(rms, 0.3 * rms_noise);
  EXPECT_LT(worst, 2.5);
  // It turns one way only: no inflection. 322 steps of 1/30 s at 42 deg/s
  // are 450.8 degrees of turn, 0.8 past the fifth multiple of R_K = 90:
  // whether the fifth crossing comes before the last sample is up to the
  // noise and the rounding (4 on x86-64, 5 on aarch64, whose compiler fuses
  // multiply-adds). Determined: every angle keyframe turned just past R_K
  // (by at most two 1.4-degree steps) from the keyframe before it.
  EXPECT_EQ(count(r.keyframes, KeyframeReason::Inflection), 0u);
  const std::size_t angle_keyframes = count(r.keyframes, KeyframeReason::Angle);
  EXPECT_GE(angle_keyframes, 4u);
  EXPECT_LE(angle_keyframes, 5u);
  for (std::size_t j = 1; j < r.keyframes.size(); ++j) {
    if (r.keyframes[j].reason != KeyframeReason::Angle) continue;
    const Eigen::Vector3d& a = r.keyframes[j - 1].s.v;
    const Eigen::Vector3d& b = r.keyframes[j].s.v;
    const double deg = std::acos(a.dot(b) / (a.norm() * b.norm())) * 180 / pi;
    EXPECT_GT(deg, p.rk_deg) << "keyframe " << j;
    EXPECT_LT(deg, p.rk_deg + 2.8) << "keyframe " << j;
  }
  std::cout << "[exp2] input " << n << " outliers " << r.outlier_indices.size() << " keyframes "
            << r.keyframes.size() << " smoothed rms " << rms << " max " << worst
            << " mm (noise rms " << rms_noise << ") reproduction vs truth rms ";
  double sq_rep = 0;
  for (const Sample& s : r.optimized)
    sq_rep += (evaluate(r.keyframes, s.t).p + r.origin - truth(s.t)).squaredNorm();
  std::cout << std::sqrt(sq_rep / r.optimized.size()) << " mm\n";
}

// Exp. 3: a crescent drawn by hand: an ellipse bent around a circle,
// p(s) = (R + W sin s) (cos phi, sin phi), phi = 1.2 cos s, R = 100 mm,
// W = 25 mm: outer arc, rounded horn, concave inner arc back, rounded horn.
// 86 points at 30 Hz, noise sigma = 1 mm, one section 0:2.9 of degree 15 (A)
// or 10 (B), R_K = 90 deg.
TEST(Experiment3, CrescentDegree15And10) {
  const int n = 86;
  const double T = (n - 1) / 30.0;
  auto truth = [&](double t) {
    const double s = 2 * pi * t / T;
    const double rad = 100 + 25 * std::sin(s), phi = 1.2 * std::cos(s);
    return Eigen::Vector3d(rad * std::cos(phi), rad * std::sin(phi), 0);
  };
  Samples in = test::sample_curve(truth, n, 1.0 / 30);
  test::add_noise(in, 1.0, 86);
  Result res[2];
  const int degrees[2] = {15, 10};
  for (int v = 0; v < 2; ++v) {
    Params p = paper_params();
    p.rd_mm_s = 1000;
    p.sections = {{0.0, 2.9, degrees[v]}};
    res[v] = process(in, p);
    const Result& r = res[v];
    EXPECT_TRUE(r.outlier_indices.empty());
    double sq = 0, worst = 0;
    for (const Sample& s : r.optimized) {
      ASSERT_TRUE(s.p.allFinite() && s.v.allFinite());
      const double e = (s.p + r.origin - truth(s.t)).norm();
      sq += e * e;
      worst = std::max(worst, e);
    }
    const double rms = std::sqrt(sq / n);
    // Degree 15: 16 parameters over 86 points -> sqrt(16/86) sigma = 0.43 mm
    // per axis, 0.75 mm in 3-D; degree 10 adds the bias of a coarser fit.
    EXPECT_LT(rms, degrees[v] == 15 ? 1.2 : 4.0) << degrees[v];
    EXPECT_LT(worst, degrees[v] == 15 ? 3.0 : 10.0) << degrees[v];
    if (degrees[v] == 15) {
      // Each inflection of the true crescent (sign change of the signed
      // curvature, found on a fine grid) has an inflection keyframe within
      // 3 samples.
      auto turn = [&](double t) {
        const double h = 1e-4;
        const Eigen::Vector3d d1 = (truth(t + h) - truth(t - h)) / (2 * h);
        const Eigen::Vector3d d2 = (truth(t + h) - 2 * truth(t) + truth(t - h)) / (h * h);
        return d1.x() * d2.y() - d1.y() * d2.x();
      };
      int found = 0;
      for (double t = 0.1; t < T - 0.1; t += 0.001) {
        if (turn(t) * turn(t + 0.001) >= 0) continue;
        ++found;
        bool near = false;
        for (const Keyframe& k : r.keyframes) {
          near |= k.reason == KeyframeReason::Inflection && std::abs(k.s.t - t) <= 3.0 / 30;
        }
        EXPECT_TRUE(near) << "true inflection at t = " << t;
      }
      EXPECT_EQ(found, 2);
    }
    std::cout << "[exp3] degree " << degrees[v] << " keyframes " << r.keyframes.size()
              << " (inflection " << count(r.keyframes, KeyframeReason::Inflection) << ", angle "
              << count(r.keyframes, KeyframeReason::Angle) << ") smoothed vs truth rms " << rms
              << " max " << worst << " mm, curve vs optimized rms "
              << r.metrics.vs_optimized.position_mm.rms << " mm\n";
  }
  // The two settings give different reproductions.
  double diff = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    diff = std::max(diff, (res[0].reproduced[i].p - res[1].reproduced[i].p).norm());
  }
  EXPECT_GT(diff, 1.0);
  std::cout << "[exp3] max difference between the two reproductions " << diff << " mm\n";
}
