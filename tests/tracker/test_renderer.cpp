// SPDX-License-Identifier: MIT
// Renderer: determinism, noise level, and agreement of the drawn tag corners
// with the projection of the model's corners (detected by libapriltag).
#include <gtest/gtest.h>

#include <iostream>
#include <opencv2/core.hpp>

#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/tag_detector.hpp"

namespace wandrec::tracker {
namespace {

using testing::pose;
using testing::rot;

TEST(Renderer, DeterministicPerSeed) {
  const Renderer r(default_cube_model(), CameraModel{});
  RenderOptions o;
  o.noise_sigma = 3.0;
  o.supersample = 1;
  const auto T = pose({10, -5, 450}, rot(30, {1, 1, 0}));
  o.seed = 7;
  const cv::Mat a = r.render(T, o);
  const cv::Mat b = r.render(T, o);
  o.seed = 8;
  const cv::Mat c = r.render(T, o);
  ASSERT_EQ(a.size(), cv::Size(640, 480));
  ASSERT_EQ(a.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(a != b), 0);
  EXPECT_GT(cv::countNonZero(a != c), 100000);
}

TEST(Renderer, NoiseHasTheRequestedSigma) {
  const Renderer r(default_cube_model(), CameraModel{});
  RenderOptions clean;
  clean.supersample = 1;
  RenderOptions noisy = clean;
  noisy.noise_sigma = 4.0;
  const auto T = pose({0, 0, 500}, rot(20, {0, 1, 0}));
  cv::Mat a, b;
  r.render(T, clean).convertTo(a, CV_64F);
  r.render(T, noisy).convertTo(b, CV_64F);
  cv::Scalar mean, sd;
  cv::meanStdDev(b - a, mean, sd);
  // Rounding to integers adds 1/12 grey level^2 of variance.
  EXPECT_NEAR(sd[0], std::sqrt(16.0 + 1.0 / 12.0), 0.1);
  EXPECT_NEAR(mean[0], 0.0, 0.05);
}

TEST(Renderer, DrawnCornersMatchProjectedCorners) {
  const CubeModel cube = default_cube_model();
  CameraModel cam;
  const Renderer r(cube, cam);
  DetectorSettings ds;
  ds.decimate = 1.0;
  TagDetector det(cube.family, ds);
  // Face -z (id 5) towards the camera, tilted; also with lens distortion.
  for (bool distorted : {false, true}) {
    if (distorted) cam.dist = {-0.15, 0.04, 0.0005, -0.0003, 0.0};
    const Renderer rd(cube, cam);
    const auto T = pose({40, -30, 400}, rot(25, {0, 1, 0}) * rot(-15, {1, 0, 0}));
    const cv::Mat im = rd.render(T, RenderOptions{});
    const auto seen = det.detect(testing::view(im));
    const TagObservation* o5 = nullptr;
    for (const auto& o : seen) {
      if (o.id == 5) o5 = &o;
    }
    ASSERT_NE(o5, nullptr) << "distorted=" << distorted;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d gt = cam.project(T * cube.corner_in_cube(*cube.face(5), k));
      const auto& c = o5->corners[static_cast<std::size_t>(k)];
      EXPECT_NEAR(c[0], gt.x(), 0.15) << "corner " << k << " distorted=" << distorted;
      EXPECT_NEAR(c[1], gt.y(), 0.15) << "corner " << k << " distorted=" << distorted;
    }
  }
}

TEST(Renderer, GridCornersMatchProjectedCorners) {
  GridTarget g;
  CameraModel cam;
  const auto T = pose({5, 10, 550}, rot(20, {1, 0.3, 0}));
  const cv::Mat im = render_grid(g, cam, T, RenderOptions{});
  DetectorSettings ds;
  ds.decimate = 1.0;
  TagDetector det(g.family, ds);
  const auto seen = det.detect(testing::view(im));
  EXPECT_EQ(seen.size(), static_cast<std::size_t>(g.rows * g.cols));
  double worst = 0.0, sq = 0.0;
  for (const auto& o : seen) {
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector3d c;
      ASSERT_TRUE(g.corner(o.id, k, c));
      const Eigen::Vector2d gt = cam.project(T * c);
      const auto& d = o.corners[static_cast<std::size_t>(k)];
      const double e = (gt - Eigen::Vector2d(d[0], d[1])).norm();
      worst = std::max(worst, e);
      sq += e * e;
    }
  }
  const double rms = std::sqrt(sq / (4.0 * static_cast<double>(seen.size())));
  std::cout << "[grid corners] RMS " << rms << " px, worst " << worst << " px\n";
  EXPECT_LT(rms, 0.2);
  EXPECT_LT(worst, 0.5);
}

}  // namespace
}  // namespace wandrec::tracker
