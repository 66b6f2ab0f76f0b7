// SPDX-License-Identifier: MIT
// Cube tracking on hard rendered frames: motion blur, a covered tag corner,
// a strong light gradient, a foreign tag in view, the cube leaving and
// re-entering the frame. A frame may give no pose; a pose more than 5 mm
// from the truth is a failure.
#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/imgproc.hpp>
#include <random>

#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::tracker {
namespace {

using testing::pose;
using testing::rot;
using testing::view;

constexpr double kWrongMm = 5.0;

// Sensor noise after the effects a test applies to a clean frame.
cv::Mat add_noise(const cv::Mat& clean, double sigma, std::uint64_t seed) {
  cv::Mat f;
  clean.convertTo(f, CV_32F);
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> n(0.0f, static_cast<float>(sigma));
  for (int r = 0; r < f.rows; ++r) {
    float* row = f.ptr<float>(r);
    for (int c = 0; c < f.cols; ++c) row[c] += n(rng);
  }
  cv::Mat out;
  f.convertTo(out, CV_8U);
  return out;
}

struct Outcome {
  int poses = 0;
  double worst_mm = 0.0;
};

// Tracks the frames in order (30 fps), comparing every pose to its truth.
Outcome run(CubeTracker& tr, const std::vector<cv::Mat>& frames,
            const std::vector<Eigen::Isometry3d>& truth, const char* name) {
  Outcome o;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto p = tr.track(view(frames[i]), static_cast<double>(i) / 30.0);
    if (!p) continue;
    ++o.poses;
    const double e = (p->sample.p - truth[i].translation()).norm();
    o.worst_mm = std::max(o.worst_mm, e);
    EXPECT_LT(e, kWrongMm) << name << " frame " << i;
  }
  std::cout << "[" << name << "] " << o.poses << "/" << frames.size() << " poses, worst "
            << o.worst_mm << " mm\n";
  return o;
}

RenderOptions clean_options() {
  RenderOptions o;
  o.blur_sigma = 0.5;
  o.supersample = 2;
  return o;
}

// A short take of the moving loop: the truth and clean frames.
void moving_take(int n, std::vector<Eigen::Isometry3d>& truth, std::vector<cv::Mat>& clean,
                 const RenderOptions& opt) {
  const Renderer r(default_cube_model(), CameraModel{});
  for (int i = 0; i < n; ++i) {
    truth.push_back(testing::moving(i, n));
    clean.push_back(r.render(truth.back(), opt));
  }
}

TEST(TrackerRobustness, MotionBlurStreak) {
  std::vector<Eigen::Isometry3d> truth;
  std::vector<cv::Mat> frames;
  moving_take(8, truth, frames, clean_options());
  // A 5 px streak, along a different direction in every frame.
  for (std::size_t i = 0; i < frames.size(); ++i) {
    cv::Mat k = cv::Mat::zeros(9, 9, CV_32F);
    const double a = 0.4 * static_cast<double>(i);
    for (int s = -2; s <= 2; ++s) {
      k.at<float>(4 + static_cast<int>(std::lround(s * std::sin(a))),
                  4 + static_cast<int>(std::lround(s * std::cos(a)))) += 0.2f;
    }
    cv::Mat blurred;
    cv::filter2D(frames[i], blurred, -1, k);
    frames[i] = add_noise(blurred, 2.0, 10 + i);
  }
  CubeTracker tr(default_cube_model(), CameraModel{}, DetectorSettings{});
  const Outcome o = run(tr, frames, truth, "motion blur 5 px");
  EXPECT_GE(o.poses, 6);  // a streak this short still tracks
}

TEST(TrackerRobustness, OneTagCornerCovered) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  // Two faces; a finger (a 16 px dark square) over one corner of each
  // tag in turn.
  const auto T = pose({-20, 10, 480}, rot(20, {0, 0, 1}) * rot(35, {0, 1, 0}));
  std::vector<cv::Mat> frames;
  std::vector<Eigen::Isometry3d> truth;
  for (const CubeFace& f : cube.faces) {
    const Eigen::Vector3d n = T.linear() * f.normal;
    if (n.dot(T * (f.normal * cube.edge_mm / 2.0)) >= 0.0) continue;  // not visible
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d c = cam.project(T * cube.corner_in_cube(f, k));
      RenderOptions o = clean_options();
      o.noise_sigma = 2.0;
      o.seed = static_cast<std::uint64_t>(20 + frames.size());
      o.occluders = {cv::Rect(static_cast<int>(c.x()) - 8, static_cast<int>(c.y()) - 8, 16, 16)};
      frames.push_back(r.render(T, o));
      truth.push_back(T);
    }
  }
  ASSERT_EQ(frames.size(), 8u);
  CubeTracker tr(cube, cam, DetectorSettings{});
  const Outcome o = run(tr, frames, truth, "one corner covered");
  EXPECT_GE(o.poses, 6);
  EXPECT_LT(o.worst_mm, 1.5);
}

TEST(TrackerRobustness, StrongLightGradient) {
  std::vector<Eigen::Isometry3d> truth;
  std::vector<cv::Mat> frames;
  moving_take(6, truth, frames, clean_options());
  // Lighting falls from 1.6x on the left to 0.3x on the right (a window at
  // one side), and a vertical gradient on top.
  for (std::size_t i = 0; i < frames.size(); ++i) {
    cv::Mat f;
    frames[i].convertTo(f, CV_32F);
    for (int y = 0; y < f.rows; ++y) {
      float* row = f.ptr<float>(y);
      for (int x = 0; x < f.cols; ++x) {
        row[x] *= static_cast<float>((1.6 - 1.3 * x / f.cols) * (0.8 + 0.4 * y / f.rows));
      }
    }
    cv::Mat g;
    f.convertTo(g, CV_8U);
    frames[i] = add_noise(g, 2.0, 30 + i);
  }
  CubeTracker tr(default_cube_model(), CameraModel{}, DetectorSettings{});
  const Outcome o = run(tr, frames, truth, "light gradient");
  EXPECT_EQ(o.poses, 6);
  EXPECT_LT(o.worst_mm, 1.5);
}

TEST(TrackerRobustness, ForeignTagInView) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  // A tag of the same family that is not on the cube (id 20), held beside
  // it, and one of the cube's own ids (2) on a card elsewhere: neither may
  // move the pose.
  TagFamilyPtr fam = make_tag_family(cube.family);
  std::vector<cv::Mat> frames;
  std::vector<Eigen::Isometry3d> truth;
  for (int i = 0; i < 4; ++i) {
    const auto T = pose({-60.0 + 10 * i, 0, 500}, rot(25, {0, 1, 0}) * rot(-20, {1, 0, 0}));
    RenderOptions o = clean_options();
    cv::Mat img = r.render(T, o);
    for (const int id : {20, 2}) {
      const TagBitmap b = tag_bitmap(*fam, id);
      cv::Mat cells(b.size, b.size, CV_8U);
      for (int y = 0; y < b.size; ++y)
        for (int x = 0; x < b.size; ++x) cells.at<std::uint8_t>(y, x) = b.at(x, y) ? 220 : 20;
      cv::Mat big;
      cv::resize(cells, big, cv::Size(60, 60), 0, 0, cv::INTER_NEAREST);
      const int x0 = id == 20 ? 480 : 60;
      big.copyTo(img(cv::Rect(x0, 60 + 20 * i, 60, 60)));
    }
    frames.push_back(add_noise(img, 2.0, 40 + static_cast<std::uint64_t>(i)));
    truth.push_back(T);
  }
  // Searching the whole frame every time, both cards are seen in every
  // frame; in the cube's region they are seen only when the whole frame is.
  for (const bool roi : {false, true}) {
    DetectorSettings s;
    s.roi = roi;
    CubeTracker tr(cube, cam, s);
    const Outcome o =
        run(tr, frames, truth, roi ? "foreign tags in view, region" : "foreign tags in view");
    EXPECT_EQ(o.poses, 4);       // the previous pose tells the cube's tag from the card's
    EXPECT_LT(o.worst_mm, 3.0);  // mostly one tag of the cube in view
    if (!roi) {
      EXPECT_GE(tr.stats().foreign_tags, 4u);  // id 20 in every frame
    }
  }
}

TEST(TrackerRobustness, CubeLeavesAndReentersTheFrame) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  // The cube slides to the right out of the view (half of it out, then
  // all), and back in, turning as it goes.
  const std::vector<double> xs{120, 200, 245, 270, 400, 400, 270, 245, 200, 120};
  std::vector<cv::Mat> frames;
  std::vector<Eigen::Isometry3d> truth;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const auto T = pose({xs[i], 20, 500},
                        rot(30 + 3.0 * static_cast<double>(i), {0, 1, 0}) * rot(-15, {1, 0, 0}));
    RenderOptions o = clean_options();
    o.noise_sigma = 2.0;
    o.seed = static_cast<std::uint64_t>(50 + i);
    frames.push_back(r.render(T, o));
    truth.push_back(T);
  }
  CubeTracker tr(cube, cam, DetectorSettings{});
  std::vector<bool> posed;
  int poses = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto p = tr.track(view(frames[i]), static_cast<double>(i) / 30.0);
    posed.push_back(p.has_value());
    if (!p) continue;
    ++poses;
    EXPECT_LT((p->sample.p - truth[i].translation()).norm(), kWrongMm) << "frame " << i;
  }
  std::cout << "[leaves and re-enters] " << poses << "/" << frames.size() << " poses\n";
  EXPECT_TRUE(posed[0] && posed[1]);   // in view
  EXPECT_FALSE(posed[4] || posed[5]);  // out of view
  EXPECT_TRUE(posed[8] && posed[9]);   // back: tracking resumes
  EXPECT_GE(tr.stats().gaps, 1u);
}

}  // namespace
}  // namespace wandrec::tracker
