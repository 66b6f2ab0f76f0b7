// SPDX-License-Identifier: MIT
// Tracking in the cube's predicted image region (DetectorSettings::roi)
// against the renderer's truth: as accurate as searching the whole frame,
// the whole frame searched when the cube leaves and comes back, fast and
// abruptly changing motion followed without losing a frame.
#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgproc.hpp>

#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::tracker {
namespace {

using testing::angle_deg;
using testing::hd_camera;
using testing::pose;
using testing::rot;
using testing::view;

struct Errors {
  int poses = 0;
  double pos_rms = 0.0, pos_max = 0.0, rot_rms = 0.0;
};

Errors track_all(CubeTracker& tr, const std::vector<cv::Mat>& frames,
                 const std::vector<Eigen::Isometry3d>& truth, double fps) {
  Errors e;
  double sq = 0.0, asq = 0.0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto p = tr.track(view(frames[i]), static_cast<double>(i) / fps);
    if (!p) continue;
    ++e.poses;
    const double d = (p->sample.p - truth[i].translation()).norm();
    const double a = angle_deg(p->sample.q, Eigen::Quaterniond(truth[i].linear()));
    sq += d * d;
    asq += a * a;
    e.pos_max = std::max(e.pos_max, d);
  }
  if (e.poses > 0) {
    e.pos_rms = std::sqrt(sq / e.poses);
    e.rot_rms = std::sqrt(asq / e.poses);
  }
  return e;
}

// Sensor noise sigma 2 and blur 0.5 px, 2x2 rays per pixel.
RenderOptions noisy(std::uint64_t seed) {
  RenderOptions o;
  o.noise_sigma = 2.0;
  o.blur_sigma = 0.5;
  o.supersample = 2;
  o.seed = seed;
  return o;
}

DetectorSettings with_roi(bool roi) {
  DetectorSettings s;
  s.roi = roi;
  return s;
}

// The tumbling take (1-3 faces, every view angle), 40 frames: the region
// search finds what the whole-frame search finds, so the poses are as good.
TEST(RegionTracking, AsAccurateAsTheWholeFrame) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  constexpr int kFrames = 40;
  std::vector<cv::Mat> frames;
  std::vector<Eigen::Isometry3d> truth;
  for (int i = 0; i < kFrames; ++i) {
    truth.push_back(testing::tumbling(i, kFrames));
    frames.push_back(r.render(truth.back(), noisy(static_cast<std::uint64_t>(700 + i))));
  }
  CubeTracker full(cube, cam, with_roi(false));
  CubeTracker roi(cube, cam, with_roi(true));
  const Errors f = track_all(full, frames, truth, 30.0);
  const Errors g = track_all(roi, frames, truth, 30.0);
  std::cout << "[region vs whole frame] whole: " << f.poses << " poses, " << f.pos_rms << " mm, "
            << f.rot_rms << " deg RMS; region: " << g.poses << " poses, " << g.pos_rms << " mm, "
            << g.rot_rms << " deg RMS; " << roi.stats().roi_frames << " frames in the region, "
            << roi.stats().full_frames << " whole\n";
  EXPECT_EQ(f.poses, kFrames);
  EXPECT_EQ(g.poses, kFrames);
  EXPECT_LE(g.pos_rms, 1.05 * f.pos_rms);
  EXPECT_LE(g.rot_rms, 1.05 * f.rot_rms);
  EXPECT_LT(g.pos_max, 1.0);
  // The region search did the work: only the first frame (no pose yet)
  // and the periodic refresh search the whole frame, unless a region
  // failed.
  EXPECT_EQ(full.stats().full_frames, static_cast<std::size_t>(kFrames));
  EXPECT_EQ(full.stats().roi_frames, 0u);
  EXPECT_GE(roi.stats().roi_frames, static_cast<std::size_t>(kFrames - 4));
  EXPECT_EQ(roi.stats().roi_frames + roi.stats().full_frames, static_cast<std::size_t>(kFrames));
  EXPECT_GT(roi.stats().detect_seconds, 0.0);
  EXPECT_GE(roi.stats().total_seconds,
            roi.stats().detect_seconds + roi.stats().pose_seconds - 1e-9);
}

// The cube slides out of the view and back: frames without it in view are
// searched whole (the region first, then the whole frame, on the frame it
// left), and on its return it is found on the first frame it shows.
TEST(RegionTracking, WholeFrameWhenTheCubeLeavesAndReturns) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  const std::vector<double> xs{0, 40, 80, 120, 400, 400, 400, -120, -80, -40};
  std::vector<cv::Mat> frames;
  std::vector<Eigen::Isometry3d> truth;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    truth.push_back(pose({xs[i], 10, 500}, rot(30, {0, 1, 0}) * rot(-20, {1, 0, 0})));
    frames.push_back(r.render(truth.back(), noisy(static_cast<std::uint64_t>(80 + i))));
  }
  CubeTracker tr(cube, cam, with_roi(true));
  std::vector<TrackerStats> after;
  std::vector<bool> posed;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto p = tr.track(view(frames[i]), static_cast<double>(i) / 30.0);
    posed.push_back(p.has_value());
    after.push_back(tr.stats());
    if (p) {
      EXPECT_LT((p->sample.p - truth[i].translation()).norm(), 1.0) << "frame " << i;
    }
  }
  for (std::size_t i : {0u, 1u, 2u, 3u, 7u, 8u, 9u}) EXPECT_TRUE(posed[i]) << "frame " << i;
  for (std::size_t i : {4u, 5u, 6u}) EXPECT_FALSE(posed[i]) << "frame " << i;
  // Frame 0: no pose yet, the whole frame. Frames 1-3: the region.
  EXPECT_EQ(after[0].full_frames, 1u);
  EXPECT_EQ(after[3].roi_frames, 3u);
  EXPECT_EQ(after[3].full_frames, 1u);
  // Frame 4: the region of the predicted cube is empty, then the whole
  // frame is searched (a fall-back); frames 5 and 6 too, while the last
  // pose is recent enough to predict from.
  EXPECT_EQ(after[4].roi_fallbacks, 1u);
  EXPECT_EQ(after[6].full_frames, 4u);
  EXPECT_EQ(after[6].roi_frames, 3u);
  // Frame 7, the cube back on the other side: found in the whole frame;
  // from frame 8 on in the region again.
  EXPECT_EQ(after[7].full_frames, 5u);
  EXPECT_EQ(after[9].roi_frames, 5u);
  EXPECT_EQ(after[9].full_frames, 5u);
}

// Fast motion with abrupt turns at 60 fps: 30 px per frame across the
// view, then a reversal within one frame, a jump of 60 px, a rush towards
// the camera, and a jump of 160 px. Constant velocity mispredicts the frame
// after each change; the region's margin or, failing that (the last jump),
// the whole-frame search on the same frame keeps every frame posed.
TEST(RegionTracking, FastMotionIsNotLost) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  std::vector<Eigen::Vector3d> at;
  for (int i = 0; i < 8; ++i) at.emplace_back(-120 + 25.0 * i, 0, 500);  // 30 px per frame
  for (int i = 0; i < 6; ++i) at.emplace_back(at.back() + Eigen::Vector3d(-25, 8, 0));  // back
  at.emplace_back(at.back() + Eigen::Vector3d(0, -50, 0));                              // jump
  for (int i = 0; i < 5; ++i) at.emplace_back(at.back() + Eigen::Vector3d(5, 0, -25));  // closer
  at.emplace_back(at.back() + Eigen::Vector3d(150, 60, 60));  // a jump of 160 px
  at.emplace_back(at.back() + Eigen::Vector3d(10, 0, 0));
  std::vector<cv::Mat> frames;
  std::vector<Eigen::Isometry3d> truth;
  for (std::size_t i = 0; i < at.size(); ++i) {
    truth.push_back(
        pose(at[i], rot(40 + 2.0 * static_cast<double>(i), {0, 1, 0}) * rot(-35, {1, 0, 0})));
    frames.push_back(r.render(truth.back(), noisy(static_cast<std::uint64_t>(300 + i))));
  }
  CubeTracker tr(cube, cam, with_roi(true));
  const Errors e = track_all(tr, frames, truth, 60.0);
  const TrackerStats s = tr.stats();
  std::cout << "[fast motion] " << e.poses << "/" << frames.size() << " poses, worst " << e.pos_max
            << " mm; " << s.roi_frames << " in the region, " << s.roi_fallbacks
            << " fell back to the whole frame\n";
  EXPECT_EQ(e.poses, static_cast<int>(frames.size()));
  EXPECT_LT(e.pos_max, 2.0);
  // Most frames, the changes of direction included, are found in the
  // region: the prediction follows the motion.
  EXPECT_GE(s.roi_frames, frames.size() - 4);
  EXPECT_EQ(s.roi_fallbacks, 1u);  // the jump of 160 px
  EXPECT_EQ(s.full_frames, 2u);    // the first frame and the jump
}

// With a region, a card with a foreign tag far from the cube is not even
// searched except on whole-frame searches.
TEST(RegionTracking, OnlyTheRegionIsSearched) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  TagFamilyPtr fam = make_tag_family(cube.family);
  const TagBitmap b = tag_bitmap(*fam, 20);
  cv::Mat cells(b.size, b.size, CV_8U);
  for (int y = 0; y < b.size; ++y)
    for (int x = 0; x < b.size; ++x) cells.at<std::uint8_t>(y, x) = b.at(x, y) ? 220 : 20;
  cv::Mat card;
  cv::resize(cells, card, cv::Size(60, 60), 0, 0, cv::INTER_NEAREST);
  DetectorSettings s = with_roi(true);
  s.roi_full_frame_every = 4;
  CubeTracker tr(cube, cam, s);
  constexpr int kFrames = 9;
  for (int i = 0; i < kFrames; ++i) {
    const auto T = pose({-60.0 + 5 * i, 0, 500}, rot(40, {0, 1, 0}) * rot(-35, {1, 0, 0}));
    RenderOptions o;
    o.blur_sigma = 0.5;
    o.supersample = 2;
    cv::Mat img = r.render(T, o);
    card.copyTo(img(cv::Rect(520, 380, 60, 60)));
    const auto p = tr.track(view(img), i / 30.0);
    ASSERT_TRUE(p.has_value()) << "frame " << i;
    EXPECT_LT((p->sample.p - T.translation()).norm(), 1.0) << "frame " << i;
    EXPECT_GE(p->tags_used, 2) << "frame " << i;
  }
  // Whole frame at frames 0, 4 and 8 (every 4th), the region otherwise.
  EXPECT_EQ(tr.stats().full_frames, 3u);
  EXPECT_EQ(tr.stats().roi_frames, 6u);
  EXPECT_EQ(tr.stats().foreign_tags, 3u);
}

// A far cube (40 mm tags about 44 px across at 0.55 m) is searched in its
// region at decimation 1; the periodic whole-frame search stays at
// `decimate` (2), a quarter of the pixels, instead of the whole frame at
// full resolution, which costs several frame periods.
TEST(RegionTracking, PeriodicWholeFrameSearchNoFinerThanDecimate) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  DetectorSettings s = with_roi(true);
  s.roi_full_frame_every = 3;
  CubeTracker tr(cube, cam, s);
  const double whole_at_decimate = cam.width * cam.height / (s.decimate * s.decimate);
  std::vector<double> searched;
  for (int i = 0; i < 7; ++i) {
    const auto T = pose({-20.0 + 4 * i, 10, 550}, rot(35, {0, 1, 0}) * rot(-30, {1, 0, 0}));
    const double before = tr.stats().searched_pixels;
    const auto p =
        tr.track(view(r.render(T, noisy(static_cast<std::uint64_t>(900 + i)))), i / 60.0);
    ASSERT_TRUE(p.has_value()) << "frame " << i;
    EXPECT_LT((p->sample.p - T.translation()).norm(), 1.0) << "frame " << i;
    searched.push_back(tr.stats().searched_pixels - before);
  }
  // Whole frame at frames 0, 3 and 6, each at `decimate`; the region, at
  // decimation 1, in between.
  EXPECT_EQ(tr.stats().full_frames, 3u);
  EXPECT_EQ(tr.stats().roi_frames, 4u);
  EXPECT_EQ(tr.stats().roi_fallbacks, 0u);
  for (int i : {0, 3, 6})
    EXPECT_DOUBLE_EQ(searched[static_cast<std::size_t>(i)], whole_at_decimate) << i;
  for (int i : {1, 2, 4, 5}) {
    EXPECT_GT(searched[static_cast<std::size_t>(i)], 0.0) << i;
    EXPECT_LT(searched[static_cast<std::size_t>(i)], whole_at_decimate) << i;
  }
}

// The cube moving away fast (0.45 to 1.2 m in a quarter second) with a
// coarse `decimate` (3): by the periodic search its tags are too small for
// the whole frame at 3, and the region, at decimation 1, still finds them
// on the same frame.
TEST(RegionTracking, RegionFollowsAPeriodicSearchThatFindsNothing) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  DetectorSettings s = with_roi(true);
  s.roi_full_frame_every = 5;
  s.decimate = 3.0;
  s.roi_tag_px = 100.0;  // region decimation 1
  CubeTracker tr(cube, cam, s);
  for (int i = 0; i < 6; ++i) {
    const auto T = pose({0, 10, 450 + 150.0 * i}, rot(35, {0, 1, 0}) * rot(-30, {1, 0, 0}));
    const auto p =
        tr.track(view(r.render(T, noisy(static_cast<std::uint64_t>(900 + i)))), i / 20.0);
    ASSERT_TRUE(p.has_value()) << "frame " << i;
    EXPECT_LT((p->sample.p - T.translation()).norm(), 5.0) << "frame " << i;  // depth at 1.2 m
  }
  // Frame 0 whole; frame 5's periodic search gave nothing, its region the pose.
  EXPECT_EQ(tr.stats().full_frames, 1u);
  EXPECT_EQ(tr.stats().roi_frames, 5u);
  EXPECT_EQ(tr.stats().roi_fallbacks, 0u);
}

// With no pose yet, a 1280x720 frame is searched whole at decimation 3
// (as many pixels as 640x480 at 2), then the region around that pose at
// the region's decimation, which gives the pose: the same as the whole
// frame searched at `decimate` (2), where the coarse search's own corners
// would be millimetres off at these distances.
TEST(RegionTracking, LargeFrameLocatedCoarselyThenPosedFromTheRegion) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam = hd_camera();
  const Renderer r(cube, cam);
  DetectorSettings coarse_only = with_roi(false);
  coarse_only.decimate = 3.0;
  for (const double z : {800.0, 1000.0}) {
    const auto T = pose({0, 10, z}, rot(35, {0, 1, 0}) * rot(-30, {1, 0, 0}));
    const cv::Mat img = r.render(T, noisy(900));
    CubeTracker located(cube, cam, with_roi(true));
    CubeTracker whole(cube, cam, with_roi(false));
    CubeTracker at_3(cube, cam, coarse_only);
    const auto a = located.track(view(img), 0.0);
    const auto b = whole.track(view(img), 0.0);
    const auto c = at_3.track(view(img), 0.0);
    ASSERT_TRUE(a && b && c) << z;
    EXPECT_LT((a->sample.p - T.translation()).norm(), 3.0) << z;  // depth at 1 m
    EXPECT_LT((a->sample.p - b->sample.p).norm(), 0.02) << z;
    EXPECT_GT((c->sample.p - b->sample.p).norm(), 1.0) << z;
    const double at_decimate_3 = cam.width * cam.height / 9.0;
    EXPECT_GT(located.stats().searched_pixels, at_decimate_3) << z;  // and the region
    EXPECT_LT(located.stats().searched_pixels, 0.7 * whole.stats().searched_pixels) << z;
    EXPECT_EQ(located.stats().full_frames, 1u);
  }
}

// A coarse search that finds nothing is followed by one at `decimate` on
// the next frame, so a cube too small for the coarse one is found a frame
// later: nothing in view is searched at 3, then 2; then a cube at 1.1 m,
// which only decimation 2 finds, is missed at 3 and found at 2.
TEST(RegionTracking, CoarseSearchThatFindsNothingIsFollowedByOneAtDecimate) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam = hd_camera();
  const Renderer r(cube, cam);
  const cv::Mat blank(cam.height, cam.width, CV_8U, cv::Scalar(128));
  const auto T = pose({0, 10, 1100}, rot(35, {0, 1, 0}) * rot(-30, {1, 0, 0}));
  const cv::Mat far = r.render(T, noisy(900));
  CubeTracker tr(cube, cam, with_roi(true));
  const double px = cam.width * cam.height;
  std::vector<double> searched;
  std::vector<bool> found;
  for (int i = 0; i < 4; ++i) {
    const double before = tr.stats().searched_pixels;
    const auto p = tr.track(view(i < 2 ? blank : far), i / 30.0);
    found.push_back(p.has_value());
    if (p) {
      EXPECT_LT((p->sample.p - T.translation()).norm(), 5.0);  // depth at 1.1 m
    }
    searched.push_back(tr.stats().searched_pixels - before);
  }
  EXPECT_EQ(found, (std::vector<bool>{false, false, false, true}));
  EXPECT_EQ(searched, (std::vector<double>{px / 9.0, px / 4.0, px / 9.0, px / 4.0}));
  EXPECT_EQ(tr.stats().full_frames, 4u);
}

}  // namespace
}  // namespace wandrec::tracker
