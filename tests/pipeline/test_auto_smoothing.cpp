// SPDX-License-Identifier: MIT
// Automatic smoothing: with no sections given, process() chooses the
// section length by generalised cross-validation. On noisy synthetic paths
// of known noise sigma, the reproduced curve must come out within 0.6 sigma
// RMS of the true path, and the samples smoothed with the chosen length
// must be about as close to the truth as with the best length of the
// series, picked by an oracle that knows the truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/discontinuities.hpp"
#include "pipeline/process.hpp"
#include "pipeline/smoothing.hpp"
#include "tests/pipeline/break_cases.hpp"
#include "tests/pipeline/synth.hpp"

namespace wandrec::pipeline {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Path {
  std::string name;
  test::Curve f;
};

std::vector<Path> paths() {
  return {
      {"circle r150 0.4 Hz",
       [](double t) {
         return Eigen::Vector3d(150 * std::cos(2 * kPi * 0.4 * t),
                                150 * std::sin(2 * kPi * 0.4 * t), 400);
       }},
      {"lissajous",
       [](double t) {
         return Eigen::Vector3d(120 * std::sin(2 * kPi * 0.7 * t),
                                80 * std::sin(2 * kPi * 1.1 * t + 0.4),
                                30 * std::sin(2 * kPi * 0.3 * t));
       }},
      {"wave and drift",
       [](double t) {
         return Eigen::Vector3d(60 * t + 40 * std::sin(2 * kPi * 1.5 * t),
                                25 * std::cos(2 * kPi * 0.5 * t), -20 * t);
       }},
  };
}

double rms_vs_truth(const Samples& s, const test::Curve& f) {
  double sum = 0.0;
  for (const Sample& x : s) sum += (x.p - f(x.t)).squaredNorm();
  return std::sqrt(sum / static_cast<double>(s.size()));
}

// The error against the truth of the smoothed samples for each length of
// the candidates' series (8 sample periods x sqrt(2)^k): the best an oracle
// that knows the truth could choose.
double oracle_rms(const Samples& noisy, const test::Curve& f, double dt) {
  double best = 1e300;
  const double span = noisy.back().t - noisy.front().t;
  for (double length = 8.0 * dt; length <= span * 1.0001; length *= std::sqrt(2.0)) {
    Samples fit = noisy;
    smooth(fit, auto_sections(noisy, length, 5), SmoothingOptions{2, false});
    best = std::min(best, rms_vs_truth(fit, f));
  }
  return best;
}

TEST(AutoSmoothing, ReproductionWithinSixTenthsSigmaOfTheTruth) {
  const double dt = 1.0 / 120;
  for (const Path& path : paths()) {
    for (double sigma : {0.5, 2.0}) {
      Samples s = test::sample_curve(path.f, 6 * 120 + 1, dt);
      test::add_noise(s, sigma, 1);
      Params p;
      p.world = true;
      const Result r = process(s, p);
      const double opt = rms_vs_truth(r.optimized, path.f);
      const double rep = rms_vs_truth(r.reproduced, path.f);
      const double oracle = oracle_rms(s, path.f, dt);
      std::printf(
          "[auto] %s sigma %.1f: length %.3f s, optimised %.3f mm (oracle %.3f), reproduced "
          "%.3f mm (%.2f sigma), %zu keyframes\n",
          path.name.c_str(), sigma, r.section_length_s, opt, oracle, rep, rep / sigma,
          r.keyframes.size());
      EXPECT_TRUE(r.section_length_chosen);
      EXPECT_LE(rep, 0.6 * sigma) << path.name << " sigma " << sigma;
      // The length chosen without the truth smooths within a tenth of the
      // best length chosen with it.
      EXPECT_LE(opt, 1.1 * oracle) << path.name << " sigma " << sigma;
    }
  }
}

// Off, or a length given: nothing is chosen, and report.json's length is
// the one given (0 = none, the samples as recorded).
TEST(AutoSmoothing, OffOrGivenLengthIsKept) {
  Samples s = test::sample_curve(paths()[0].f, 6 * 120 + 1, 1.0 / 120);
  test::add_noise(s, 1.0, 2);
  Params p;
  p.world = true;
  p.auto_smoothing = false;
  const Result off = process(s, p);
  EXPECT_FALSE(off.section_length_chosen);
  EXPECT_EQ(off.section_length_s, 0.0);
  EXPECT_TRUE(off.sections.empty());
  for (std::size_t i = 0; i < s.size(); ++i) EXPECT_EQ(off.optimized[i].p, s[i].p) << i;
  p.auto_smoothing = true;
  p.section_length_s = 0.5;
  const Result given = process(s, p);
  EXPECT_FALSE(given.section_length_chosen);
  EXPECT_EQ(given.section_length_s, 0.5);
  EXPECT_FALSE(given.sections.empty());
  // The paper method does not choose.
  EXPECT_FALSE(paper_params().auto_smoothing);
}

// A bounce is a break, not fast motion: the length is chosen on the pieces
// between the breaks (as they are smoothed), not across them, where only
// short sections could follow the turn.
TEST(AutoSmoothing, LengthIsChosenBetweenVelocityBreaks) {
  const test::BreakCase c = test::bouncing_ball();
  const Samples s = c.samples();
  Params p;
  p.world = true;
  const Result r = process(s, p);
  ASSERT_EQ(r.breaks.size(), 5u);
  const double across = choose_section_length(s, p.section_degree, p.joint_continuity).length_s;
  Samples blind = s;
  std::vector<Break> breaks = r.breaks;
  std::vector<std::string> warnings;
  smooth_between_breaks(blind, breaks, {}, across, p.section_degree, SmoothingOptions{}, warnings);
  const double rms_between = rms_vs_truth(r.optimized, c.truth);
  const double rms_across = rms_vs_truth(blind, c.truth);
  std::printf(
      "[auto] bounce: length %.3f s between breaks (%.3f mm from the truth), %.3f s "
      "across them (%.3f mm)\n",
      r.section_length_s, rms_between, across, rms_across);
  EXPECT_GT(r.section_length_s, 2 * across);
  EXPECT_LT(rms_between, 0.6 * rms_across);
}

// The score of every length of the series (the candidates' lengths and
// score as choose_section_length defines them), for a take of one window.
struct Scored {
  double length_s;
  double gcv;
};
std::vector<Scored> every_length(const Samples& s, const WindowFit& fit) {
  std::vector<Scored> out;
  const double span = s.back().t - s.front().t;
  const double period = span / static_cast<double>(s.size() - 1);
  for (double length = 8.0 * period; length <= span * 1.0001; length *= std::sqrt(2.0)) {
    Samples w = s;
    const std::vector<SectionFit> fits = fit(w, 0, length);
    double rss = 0.0, free = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) rss += (w[i].p - s[i].p).squaredNorm();
    for (const SectionFit& f : fits) {
      free += f.section.degree + 1 - (f.joined_to_next >= 0 ? f.joined_to_next + 1 : 0);
    }
    const auto n = static_cast<double>(s.size());
    out.push_back({length, n * (rss / 3.0) / ((n - free) * (n - free))});
  }
  return out;
}

// The search tries every other length, then the two beside the best: it
// finds the length of the lowest score of the whole series (the first of
// equal ones) with fewer fits.
TEST(AutoSmoothing, SearchFindsTheBestLengthOfTheSeriesWithFewerFits) {
  const double dt = 1.0 / 120;
  const WindowFit plain = [](Samples& w, std::size_t, double length) {
    return smooth(w, auto_sections(w, length, 5), SmoothingOptions{2, false});
  };
  std::vector<std::pair<std::string, Samples>> takes;
  for (const Path& path : paths()) {
    for (double sigma : {0.5, 2.0}) {
      Samples s = test::sample_curve(path.f, 6 * 120 + 1, dt);
      test::add_noise(s, sigma, 3);
      takes.emplace_back(path.name, s);
    }
  }
  for (const auto& [name, s] : takes) {
    const std::vector<Scored> all = every_length(s, plain);
    const auto lowest = std::min_element(
        all.begin(), all.end(), [](const auto& a, const auto& b) { return a.gcv < b.gcv; });
    const SectionLengthChoice c = choose_section_length(s, 5, plain);
    EXPECT_EQ(c.length_s, lowest->length_s) << name;
    EXPECT_DOUBLE_EQ(c.gcv_mm2, lowest->gcv) << name;
    EXPECT_LT(c.candidates, static_cast<int>(all.size())) << name;
  }
  // Between the bounce's breaks every length past its longest piece fits
  // the same sections: the shortest of them is kept.
  Params p;
  p.world = true;
  const SmoothedTake st = smooth_take(test::bouncing_ball().samples(), p);
  const std::vector<Break>& found = st.result.breaks;
  ASSERT_EQ(found.size(), 5u);
  // The samples outlier removal kept, before smoothing.
  Samples kept;
  for (std::size_t i = 0, k = 0; i < st.result.input.size(); ++i) {
    if (k < st.result.outlier_indices.size() && st.result.outlier_indices[k] == i) {
      ++k;
      continue;
    }
    kept.push_back(st.result.input[i]);
  }
  ASSERT_EQ(kept.size(), st.result.optimized.size());
  const std::vector<Scored> all = every_length(kept, [&](Samples& w, std::size_t, double length) {
    std::vector<Break> breaks = found;
    std::vector<std::string> warnings;
    return smooth_between_breaks(w, breaks, {}, length, 5, SmoothingOptions{2, false}, warnings);
  });
  ASSERT_GE(all.size(), 3u);
  EXPECT_EQ(all[all.size() - 1].gcv, all[all.size() - 2].gcv);
  const auto lowest = std::min_element(all.begin(), all.end(),
                                       [](const auto& a, const auto& b) { return a.gcv < b.gcv; });
  EXPECT_EQ(choose_section_length(kept, found, 5, 2).length_s, lowest->length_s);
  EXPECT_EQ(st.result.section_length_s, lowest->length_s);
}

// The search on a designed score curve (each length's samples moved by the
// root of its score, one free coefficient): a single rise past the best
// does not end it, the lengths beside the best are tried, and of equal
// scores the shorter length is kept.
TEST(AutoSmoothing, SearchFollowsTheScoresPastOneRise) {
  const Samples s = test::sample_curve(paths()[0].f, 721, 1.0 / 120);
  const double first = 8.0 / 120;
  auto run = [&](const std::vector<double>& scores) {
    const WindowFit designed = [&](Samples& w, std::size_t, double length) {
      const auto k = static_cast<std::size_t>(
          std::lround(std::log(length / first) / std::log(std::sqrt(2.0))));
      for (Sample& x : w) x.p.x() += std::sqrt(scores.at(k));
      SectionFit f;
      f.section = {w.front().t, w.back().t, 0};
      f.count = w.size();
      return std::vector<SectionFit>{f};
    };
    return choose_section_length(s, 5, designed);
  };
  // Lengths 8 .. 8 sqrt(2)^12 = 512 sample periods (k = 0 .. 12; the take spans 720).
  //                         k: 0  1  2  3    4  5    6  7  8  9 10 11 12
  const SectionLengthChoice a = run({5, 9, 4, 9, 4.5, 9, 3.0, 2, 6, 9, 7, 9, 8});
  EXPECT_NEAR(a.length_s, first * std::pow(std::sqrt(2.0), 7), 1e-12);
  EXPECT_EQ(a.candidates, 8);  // k = 0, 2, ..., 10 and 5, 7
  const SectionLengthChoice b = run({5, 9, 4, 9, 4.5, 2, 3.0, 9, 6, 9, 7, 9, 8});
  EXPECT_NEAR(b.length_s, first * std::pow(std::sqrt(2.0), 5), 1e-12);
  const SectionLengthChoice c = run({5, 9, 4, 9, 3.0, 3, 3.0, 9, 3, 9, 7, 9, 8});
  EXPECT_NEAR(c.length_s, first * std::pow(std::sqrt(2.0), 4), 1e-12);
}

}  // namespace
}  // namespace wandrec::pipeline
