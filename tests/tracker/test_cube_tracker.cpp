// SPDX-License-Identifier: MIT
// Cube tracking against the renderer's ground truth: accuracy over a moving
// trajectory, 1/2/3 visible faces, gaps instead of garbage, world frame.
#include <gtest/gtest.h>

#include <iostream>

#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::tracker {
namespace {

using testing::angle_deg;
using testing::moving;
using testing::pose;
using testing::rot;
using testing::view;
using testing::visible_faces;

Eigen::Quaterniond quat(const Eigen::Isometry3d& T) {
  return Eigen::Quaterniond(T.linear());
}

TEST(CubeTracker, MovingTrajectoryAccuracyAt640x480WithNoise) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  CubeTracker tr(cube, cam, DetectorSettings{});
  constexpr int kFrames = 30;
  double sq = 0.0, worst = 0.0, asq = 0.0, aworst = 0.0;
  int tracked = 0;
  for (int i = 0; i < kFrames; ++i) {
    const auto T = moving(i, kFrames);
    RenderOptions o;
    o.noise_sigma = 4.0;  // moderate sensor noise
    o.blur_sigma = 0.6;
    o.seed = static_cast<std::uint64_t>(i + 1);
    const auto p = tr.track(view(r.render(T, o)), i / 30.0);
    if (!p) continue;
    ++tracked;
    const double e = (p->sample.p - T.translation()).norm();
    const double a = angle_deg(p->sample.q, quat(T));
    sq += e * e;
    asq += a * a;
    worst = std::max(worst, e);
    aworst = std::max(aworst, a);
    EXPECT_DOUBLE_EQ(p->sample.t, i / 30.0);
    EXPECT_LT(p->reprojection_error_px, 1.0);
  }
  const double rms = std::sqrt(sq / tracked), arms = std::sqrt(asq / tracked);
  std::cout << "[accuracy] " << tracked << "/" << kFrames << " frames, position RMS " << rms
            << " mm, max " << worst << " mm; orientation RMS " << arms << " deg, max " << aworst
            << " deg\n";
  EXPECT_EQ(tracked, kFrames);
  EXPECT_LT(rms, 1.0);  // the accuracy goal at 0.5 m for a 50 mm cube
  EXPECT_LT(worst, 2.0);
  EXPECT_LT(arms, 0.5);
  EXPECT_LT(aworst, 1.0);
  EXPECT_EQ(tr.stats().poses, static_cast<std::size_t>(tracked));
  EXPECT_EQ(tr.stats().gaps, 0u);
}

TEST(CubeTracker, OneTwoAndThreeVisibleFaces) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  // A frontal single tag pins the orientation least (perspective is weak):
  // its tolerances are wider. Every visible face is used, the oblique ones
  // (up to 60 degrees here) included.
  struct Case {
    int faces;
    Eigen::Isometry3d T;
    double max_mm, max_deg;
  };
  const std::vector<Case> cases{
      {1, pose({20, -10, 500}, rot(-10, {0, 0, 1})), 2.5, 4.0},
      {2, pose({-30, 20, 500}, rot(40, {0, 1, 0})), 0.6, 0.4},
      {3, pose({10, 15, 480}, rot(-33, {1, 0, 0}) * rot(45, {0, 1, 0})), 0.6, 0.4},
  };
  for (const Case& c : cases) {
    ASSERT_EQ(visible_faces(cube, c.T), c.faces);
    CubeTracker tr(cube, cam, DetectorSettings{});
    RenderOptions o;
    o.noise_sigma = 3.0;
    o.seed = static_cast<std::uint64_t>(c.faces);
    const auto p = tr.track(view(r.render(c.T, o)), 1.0);
    ASSERT_TRUE(p.has_value()) << c.faces << " faces";
    EXPECT_EQ(p->tags_used, c.faces);
    const double e = (p->sample.p - c.T.translation()).norm();
    const double a = angle_deg(p->sample.q, quat(c.T));
    std::cout << "[faces] " << c.faces << " visible: position error " << e << " mm, orientation "
              << a << " deg, reprojection " << p->reprojection_error_px << " px\n";
    EXPECT_LT(e, c.max_mm);
    EXPECT_LT(a, c.max_deg);
  }
}

// The accuracy goal on a short tumbling take (1-3 faces at every view
// angle, noise sigma 2, blur 0.5 px): at most 0.5 mm and 0.3 degrees RMS at
// 640x480. The limits asserted are tighter than the goal, as the tracker
// does better (docs/tracking.md). On the longer take of bench_tracker the
// detector's own corners (no refinement) give about 0.5 mm and 0.5
// degrees, and leaving faces beyond 55 degrees out gives about 1.1 tags per
// pose where all visible faces give 1.5.
TEST(CubeTracker, TumblingTakeAccuracyAt640x480) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  CubeTracker tr(cube, cam, DetectorSettings{});
  constexpr int kFrames = 20;
  double sq = 0.0, worst = 0.0, asq = 0.0, aworst = 0.0, tags = 0.0;
  int tracked = 0;
  for (int i = 0; i < kFrames; ++i) {
    const auto T = testing::tumbling(i, kFrames);
    RenderOptions o;
    o.noise_sigma = 2.0;
    o.blur_sigma = 0.5;
    o.seed = static_cast<std::uint64_t>(500 + i);
    const auto p = tr.track(view(r.render(T, o)), i / 30.0);
    if (!p) continue;
    ++tracked;
    tags += p->tags_used;
    const double e = (p->sample.p - T.translation()).norm();
    const double a = angle_deg(p->sample.q, quat(T));
    sq += e * e;
    asq += a * a;
    worst = std::max(worst, e);
    aworst = std::max(aworst, a);
  }
  ASSERT_GT(tracked, 0);
  const double rms = std::sqrt(sq / tracked), arms = std::sqrt(asq / tracked);
  std::cout << "[tumbling] " << tracked << "/" << kFrames << " frames, position RMS " << rms
            << " mm, max " << worst << " mm; orientation RMS " << arms << " deg, max " << aworst
            << " deg; " << tags / tracked << " tags per pose\n";
  EXPECT_EQ(tracked, kFrames);
  EXPECT_LT(rms, 0.3);
  EXPECT_LT(arms, 0.2);
  EXPECT_LT(worst, 0.8);
  EXPECT_LT(aworst, 0.6);
  EXPECT_GT(tags / tracked, 1.4);
}

TEST(CubeTracker, OccludedTagsGiveGapsNotGarbage) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  CubeTracker tr(cube, cam, DetectorSettings{});
  const auto T = pose({0, 0, 500}, rot(30, {0, 1, 0}) * rot(-20, {1, 0, 0}));
  RenderOptions clear;
  clear.noise_sigma = 2.0;
  RenderOptions covered = clear;
  covered.occluders = {cv::Rect(250, 170, 140, 140)};  // a hand over the whole cube
  std::vector<bool> got;
  const std::vector<bool> occluded{false, true, true, true, false, true};
  for (std::size_t i = 0; i < occluded.size(); ++i) {
    const auto p =
        tr.track(view(r.render(T, occluded[i] ? covered : clear)), 0.1 * static_cast<double>(i));
    got.push_back(p.has_value());
    if (p) {
      EXPECT_LT((p->sample.p - T.translation()).norm(), 1.5);
    }
  }
  for (std::size_t i = 0; i < occluded.size(); ++i) EXPECT_EQ(got[i], !occluded[i]) << i;
  const TrackerStats s = tr.stats();
  EXPECT_EQ(s.frames, 6u);
  EXPECT_EQ(s.poses, 2u);
  EXPECT_EQ(s.frames_without_tags, 4u);
  EXPECT_EQ(s.gaps, 2u);
  const auto gaps = tr.gaps();
  ASSERT_EQ(gaps.size(), 2u);
  EXPECT_DOUBLE_EQ(gaps[0].t_first, 0.1);
  EXPECT_DOUBLE_EQ(gaps[0].t_last, 0.30000000000000004);
  EXPECT_EQ(gaps[0].frames, 3u);
  EXPECT_EQ(gaps[1].frames, 1u);
}

TEST(CubeTracker, NoCubeNoPose) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  CubeTracker tr(cube, cam, DetectorSettings{});
  cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(128));
  EXPECT_FALSE(tr.track(view(flat), 0.0).has_value());
  cv::Mat noise(480, 640, CV_8UC1);
  cv::RNG rng(3);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  EXPECT_FALSE(tr.track(view(noise), 0.1).has_value());
  // Tags of another cube (ids 10..15) are not ours.
  CubeModel other = default_cube_model();
  for (auto& f : other.faces) f.id += 10;
  finalize_cube_model(other);
  const Renderer r(other, cam);
  EXPECT_FALSE(
      tr.track(view(r.render(pose({0, 0, 500}, rot(30, {0, 1, 0})), RenderOptions{})), 0.2));
  EXPECT_GE(tr.stats().foreign_tags, 2u);
  EXPECT_EQ(tr.stats().poses, 0u);
  // A frame of the wrong size is an error, not a guess.
  cv::Mat small(240, 320, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(tr.track(view(small), 0.3), std::invalid_argument);
}

TEST(CubeTracker, SingleTagNeverReturnsAFlippedPose) {
  // Far and small single tags are where the two square-PnP solutions compete.
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  int returned = 0, rejected = 0;
  for (int i = 0; i < 8; ++i) {
    CubeTracker tr(cube, cam, DetectorSettings{});  // no previous pose
    // Tilted 16..30 degrees: a flipped solution would be 32..60 degrees off.
    const double tilt = (i % 2 ? 1 : -1) * (16.0 + 2.0 * i);
    const auto T = pose({-80.0 + 20 * i, 10, 1100}, rot(tilt, {1, 0.4 * i - 1.5, 0}));
    RenderOptions o;
    o.noise_sigma = 4.0;
    o.seed = static_cast<std::uint64_t>(40 + i);
    const auto p = tr.track(view(r.render(T, o)), 0.0);
    if (!p) {
      ++rejected;
      EXPECT_EQ(tr.stats().rejected_ambiguous + tr.stats().frames_without_tags, 1u);
      continue;
    }
    ++returned;
    EXPECT_LT(angle_deg(p->sample.q, quat(T)), 10.0) << i;
  }
  std::cout << "[single tag at 1.1 m] " << returned << " poses, " << rejected << " rejected\n";
  EXPECT_GT(returned, 0);
}

TEST(CubeTracker, PreviousPoseResolvesSingleTagAmbiguity) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  CubeTracker tr(cube, cam, DetectorSettings{});
  // A sweep from a two-face view into a far single-face one, 30 fps.
  int poses = 0;
  for (int i = 0; i < 10; ++i) {
    const double u = i / 9.0;
    const auto T = pose({0, 0, 500 + 600 * u},
                        rot(35 * (1 - u) + 12 * u, {0, 1, 0}) * rot(-10 * u, {1, 0, 0}));
    RenderOptions o;
    o.noise_sigma = 3.0;
    o.seed = static_cast<std::uint64_t>(60 + i);
    const auto p = tr.track(view(r.render(T, o)), i / 30.0);
    ASSERT_TRUE(p.has_value()) << i;
    ++poses;
    // A flip would be off by about twice the tilt (> 20 degrees here).
    EXPECT_LT(angle_deg(p->sample.q, quat(T)), 6.0) << i;
  }
  EXPECT_EQ(tr.stats().rejected_ambiguous, 0u);
  EXPECT_EQ(poses, 10);
}

TEST(CubeTracker, WorldFrameFromCameraPose) {
  const CubeModel cube = default_cube_model();
  CameraModel cam;
  Eigen::Isometry3d wc = Eigen::Isometry3d::Identity();
  wc.linear() = rot(-90, {1, 0, 0}).toRotationMatrix();  // camera looking along world +y
  wc.translation() = Eigen::Vector3d(100, -200, 1200);
  cam.world_from_camera = wc;
  const Renderer r(cube, cam);
  const Eigen::Isometry3d world_pose =
      pose({120, 300, 1180}, rot(30, {0, 0, 1}) * rot(20, {1, 0, 0}));
  const Eigen::Isometry3d cam_pose = r.camera_from(world_pose);
  ASSERT_GT(cam_pose.translation().z(), 400.0);
  CubeTracker tr(cube, cam, DetectorSettings{});
  const auto p = tr.track(view(r.render(cam_pose, RenderOptions{})), 0.0);
  ASSERT_TRUE(p.has_value());
  EXPECT_LT((p->sample.p - world_pose.translation()).norm(), 1.0);
  EXPECT_LT(angle_deg(p->sample.q, quat(world_pose)), 0.5);
}

}  // namespace
}  // namespace wandrec::tracker
