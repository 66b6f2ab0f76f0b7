// SPDX-License-Identifier: MIT
// The Bezier reproduction of method.md step 3 against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "pipeline/bezier.hpp"

using wandrec::pipeline::evaluate;
using wandrec::pipeline::evaluate_segment;
using wandrec::pipeline::Keyframe;
using wandrec::pipeline::Sample;

namespace {
Sample make(double t, Eigen::Vector3d p, Eigen::Vector3d v) {
  Sample s;
  s.t = t;
  s.p = p;
  s.v = v;
  return s;
}
}  // namespace

TEST(Bezier, ReproducesACubicExactly) {
  // x(t) = t^3 - 2t^2 + 3, a cubic is its own Hermite interpolant.
  auto x = [](double t) { return t * t * t - 2 * t * t + 3; };
  auto dx = [](double t) { return 3 * t * t - 4 * t; };
  const double t0 = 0.5, t1 = 2.25;
  Sample a = make(t0, {x(t0), 0, 0}, {dx(t0), 0, 0});
  Sample b = make(t1, {x(t1), 0, 0}, {dx(t1), 0, 0});
  for (int i = 0; i <= 20; ++i) {
    const double t = t0 + (t1 - t0) * i / 20.0;
    auto c = evaluate_segment(a, b, t);
    EXPECT_NEAR(c.p.x(), x(t), 1e-12) << "t=" << t;
    EXPECT_NEAR(c.v.x(), dx(t), 1e-11) << "t=" << t;
  }
}

TEST(Bezier, PassesThroughKeyframesWithTheirVelocity) {
  std::vector<Keyframe> k(3);
  k[0].s = make(0.0, {0, 0, 0}, {10, 0, 0});
  k[1].s = make(1.0, {10, 5, 0}, {0, 20, 0});
  k[2].s = make(3.0, {0, 30, 7}, {-5, 0, 1});
  for (const auto& kf : k) {
    auto c = evaluate(k, kf.s.t);
    EXPECT_LT((c.p - kf.s.p).norm(), 1e-12);
    EXPECT_LT((c.v - kf.s.v).norm(), 1e-12);
  }
  // Clamped outside the keyframe span.
  EXPECT_LT((evaluate(k, -1.0).p - k[0].s.p).norm(), 1e-12);
  EXPECT_LT((evaluate(k, 9.0).p - k[2].s.p).norm(), 1e-12);
  // 1e300 is a time past the end like 9 (held), infinity is not a time:
  // NaN and both infinities throw, as the emitted Lua and JS do, rather
  // than hold an end pose (infinity) or return NaN.
  EXPECT_LT((evaluate(k, 1e300).p - k[2].s.p).norm(), 1e-12);
  EXPECT_LT((evaluate(k, -1e300).p - k[0].s.p).norm(), 1e-12);
  for (double t : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    try {
      evaluate(k, t);
      ADD_FAILURE() << "evaluate(" << t << ") returned";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("evaluate: time is not finite"), std::string::npos)
          << e.what();
    }
  }
  std::vector<Keyframe> one(k.begin(), k.begin() + 1);  // one keyframe: no span to clamp to
  EXPECT_THROW(evaluate(one, HUGE_VAL), std::invalid_argument);
}

TEST(Bezier, OrientationIsSlerp) {
  Sample a = make(0, {0, 0, 0}, {0, 0, 0});
  Sample b = make(2, {0, 0, 0}, {0, 0, 0});
  b.q = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  auto c = evaluate_segment(a, b, 0.5);  // a quarter of the way: 22.5 degrees
  EXPECT_NEAR(Eigen::AngleAxisd(c.q).angle(), M_PI / 8, 1e-12);
}
