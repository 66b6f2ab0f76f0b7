// SPDX-License-Identifier: MIT
// The motion prior (DetectorSettings::motion_prior) against the renderer's
// ground truth: on a fast take with sudden reversals it is never further
// from the truth than the last-pose rule and adds no lag (the mean error
// along the motion stays zero), and on a far single tag spinning fast it
// keeps the flip that the last-pose rule loses.
#include <gtest/gtest.h>

#include <functional>
#include <iostream>
#include <vector>

#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::tracker {
namespace {

using testing::angle_deg;
using testing::pose;
using testing::rot;

constexpr double kFps = 60.0;

struct TakeFrame {
  Eigen::Isometry3d truth;
  Eigen::Vector3d velocity;  // mm/s, of the truth at this frame
  cv::Mat image;
};

// Per-frame errors of one run over a take.
struct TakeRun {
  std::vector<std::optional<TrackedPose>> poses;
  TrackerStats stats;
};

TakeRun track(const std::vector<TakeFrame>& take, bool motion_prior) {
  const CubeModel cube = default_cube_model();
  DetectorSettings s;
  s.motion_prior = motion_prior;
  CubeTracker tr(cube, CameraModel{}, s);
  TakeRun run;
  for (std::size_t i = 0; i < take.size(); ++i) {
    run.poses.push_back(tr.track(testing::view(take[i].image), static_cast<double>(i) / kFps));
  }
  run.stats = tr.stats();
  return run;
}

std::vector<TakeFrame> render(const std::vector<Eigen::Isometry3d>& truth, std::uint64_t seed) {
  const CubeModel cube = default_cube_model();
  const Renderer r(cube, CameraModel{});
  std::vector<TakeFrame> take;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    RenderOptions o;
    o.noise_sigma = 2.0;
    o.blur_sigma = 0.5;
    o.seed = seed + i;
    const std::size_t a = i == 0 ? 0 : i - 1, b = i + 1 < truth.size() ? i + 1 : i;
    const Eigen::Vector3d v =
        (truth[b].translation() - truth[a].translation()) * kFps / static_cast<double>(b - a);
    take.push_back({truth[i], v, r.render(truth[i], o)});
  }
  return take;
}

struct Errors {
  int poses = 0;
  double rms_mm = 0.0, max_mm = 0.0, rms_deg = 0.0, max_deg = 0.0;
  double along_mean_mm = 0.0;  // mean signed error along the motion (lag < 0)
  int flipped = 0;             // orientation more than 5 degrees off
};

Errors errors(const std::vector<TakeFrame>& take, const TakeRun& run) {
  Errors e;
  double sq = 0.0, asq = 0.0;
  for (std::size_t i = 0; i < take.size(); ++i) {
    if (!run.poses[i]) continue;
    const pipeline::Sample& s = run.poses[i]->sample;
    const Eigen::Vector3d d = s.p - take[i].truth.translation();
    const double a = angle_deg(s.q, Eigen::Quaterniond(take[i].truth.linear()));
    ++e.poses;
    sq += d.squaredNorm();
    asq += a * a;
    e.max_mm = std::max(e.max_mm, d.norm());
    e.max_deg = std::max(e.max_deg, a);
    e.along_mean_mm += d.dot(take[i].velocity.normalized());
    e.flipped += a > 5.0;
  }
  if (e.poses > 0) {
    e.rms_mm = std::sqrt(sq / e.poses);
    e.rms_deg = std::sqrt(asq / e.poses);
    e.along_mean_mm /= e.poses;
  }
  return e;
}

void print(const char* what, const Errors& e, const TrackerStats& s) {
  std::cout << "[motion prior] " << what << ": " << e.poses << " poses, position RMS " << e.rms_mm
            << " mm, max " << e.max_mm << " mm; orientation RMS " << e.rms_deg << " deg, max "
            << e.max_deg << " deg; mean error along the motion " << e.along_mean_mm << " mm; "
            << e.flipped << " flipped (> 5 deg), " << s.rejected_ambiguous
            << " rejected as ambiguous\n";
}

// Frame i of a take at kFps is at(i / kFps).
std::vector<Eigen::Isometry3d> take_of(int frames,
                                       const std::function<Eigen::Isometry3d(double)>& at) {
  std::vector<Eigen::Isometry3d> out;
  out.reserve(static_cast<std::size_t>(frames));
  for (int i = 0; i < frames; ++i) out.push_back(at(i / kFps));
  return out;
}

// A zigzag in time: rises from 0 to period/2, then falls back to 0.
double zigzag_leg(double t, double period) {
  const double phase = std::fmod(t, period);
  return phase < period / 2 ? phase : period - phase;
}

// A hand jerking the cube: 600 mm/s across the view, reversed within one
// frame every 0.25 s, with a spin of 720 deg/s about a tilted axis that
// reverses with it, 0.45-0.5 m away.
Eigen::Isometry3d zigzag(double t) {
  const double leg = zigzag_leg(t, 0.5);
  return pose({-75.0 + 600.0 * leg, 20.0 - 80.0 * leg, 470.0 + 60.0 * leg},
              rot(720.0 * leg, {0.4, 1, 0.3}) * rot(25, {1, 0, 0}) * rot(20, {0, 1, 0}));
}

// The prior may only choose among the measurement's own solutions: with
// it, no frame is further from the truth than without it by more than
// the solver's tolerance, and the error along the motion (a lag would be
// negative, an overshoot at the reversals positive) stays zero.
void expect_no_lag(const std::vector<TakeFrame>& take, const char* name) {
  const TakeRun off = track(take, false);
  const TakeRun on = track(take, true);
  const Errors e_off = errors(take, off);
  const Errors e_on = errors(take, on);
  print((std::string(name) + ", last pose").c_str(), e_off, off.stats);
  print((std::string(name) + ", constant velocity").c_str(), e_on, on.stats);
  EXPECT_GE(e_on.poses, e_off.poses) << name;
  EXPECT_LE(e_on.rms_mm, 1.02 * e_off.rms_mm + 0.01) << name;
  EXPECT_LE(e_on.rms_deg, 1.02 * e_off.rms_deg + 0.01) << name;
  EXPECT_LE(e_on.max_mm, 1.05 * e_off.max_mm + 0.05) << name;
  EXPECT_LE(e_on.max_deg, 1.05 * e_off.max_deg + 0.05) << name;
  EXPECT_LE(e_on.flipped, e_off.flipped) << name;
  // At 600 mm/s and 60 fps one frame of lag is 10 mm behind: the mean
  // error along the motion stays within a tenth of that.
  EXPECT_LT(std::abs(e_on.along_mean_mm), 1.0) << name;
}

TEST(MotionPrior, NoLagOnAFastZigzag) {
  expect_no_lag(render(take_of(32, zigzag), 900), "zigzag");
}

// One face, 0.6 m away, shaken: 600 mm/s across the view and 400 deg/s of
// tilt, both reversed within a frame every 0.1 s.
Eigen::Isometry3d shake(double t) {
  const double leg = zigzag_leg(t, 0.2);
  return pose({-30.0 + 600.0 * leg, 15.0, 600.0 - 100.0 * leg},
              rot(-20.0 + 400.0 * leg, {0.3, 1, 0}));
}

TEST(MotionPrior, NoLagOnAShakenSingleFace) {
  expect_no_lag(render(take_of(36, shake), 700), "shaken face");
}

// Far single faces spinning through frontal at 600 deg/s, 60 fps (10
// degrees a frame), about three axes in the tag's plane: near frontal
// their two square-PnP solutions mirror each other about the truth, and
// the last pose, a frame behind, lies nearer the mirror or between the two.
std::vector<Eigen::Isometry3d> spins() {
  const std::vector<Eigen::Vector3d> axes{{0, 1, 0}, {1, 0, 0}, {1, 1, 0}};
  std::vector<Eigen::Isometry3d> out;
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const auto sweep = take_of(9, [&](double t) {
      // -45 + 10 i degrees: never within 5 degrees of frontal.
      return pose({-40.0 + 30.0 * k + 100.0 * t, 10.0, 850.0 + 50.0 * k},
                  rot(-45.0 + 600.0 * t, axes[k]));
    });
    out.insert(out.end(), sweep.begin(), sweep.end());
  }
  return out;
}

TEST(MotionPrior, FewerFlipsOnFastSpinningFarTags) {
  const auto take = render(spins(), 950);
  // Each sweep is its own take: the tracker starts afresh.
  Errors e_off, e_on;
  for (std::ptrdiff_t sweep = 0; sweep < 3; ++sweep) {
    const std::vector<TakeFrame> part(take.begin() + 9 * sweep, take.begin() + 9 * sweep + 9);
    const Errors off = errors(part, track(part, false));
    const Errors on = errors(part, track(part, true));
    std::cout << "[motion prior] sweep " << sweep << ": flipped " << off.flipped << " -> "
              << on.flipped << ", orientation max " << off.max_deg << " -> " << on.max_deg
              << " deg, poses " << off.poses << " -> " << on.poses << "\n";
    e_off.flipped += off.flipped;
    e_on.flipped += on.flipped;
    e_off.poses += off.poses;
    e_on.poses += on.poses;
    e_off.max_deg = std::max(e_off.max_deg, off.max_deg);
    e_on.max_deg = std::max(e_on.max_deg, on.max_deg);
  }
  std::cout << "[motion prior] far spins: flipped " << e_off.flipped << " -> " << e_on.flipped
            << " of " << take.size() << " frames, poses " << e_off.poses << " -> " << e_on.poses
            << ", orientation max " << e_off.max_deg << " -> " << e_on.max_deg << " deg\n";
  EXPECT_LT(e_on.flipped, e_off.flipped);
  EXPECT_GE(e_on.poses, e_off.poses);
}

}  // namespace
}  // namespace wandrec::tracker
