// SPDX-License-Identifier: MIT
// Corner refinement against the renderer's truth: refined corners of
// decimated detections land closer to the projected model corners than the
// detector's, their covariance predicts their error, lens distortion is
// handled, and a covered corner is placed by its edges.
#include <gtest/gtest.h>

#include <iostream>

#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/corner_refine.hpp"
#include "tracker/tag_detector.hpp"

namespace wandrec::tracker {
namespace {

using testing::pose;
using testing::rot;
using testing::view;

struct CornerErrors {
  double detector_sq = 0.0;  // sum of squared errors, px^2
  double refined_sq = 0.0;
  double mahalanobis = 0.0;  // sum of e' C^-1 e over refined corners
  int corners = 0;
  int refused = 0;  // tags the refinement gave up on
};

// Detects the cube in one rendered view and compares every corner to the
// projection of the model's corner.
void measure(const CubeModel& cube, const CameraModel& cam, const Eigen::Isometry3d& T,
             const RenderOptions& o, CornerErrors& out) {
  const Renderer r(cube, cam);
  const cv::Mat img = r.render(T, o);
  TagDetector det(cube.family, DetectorSettings{});  // decimate 2
  const int cells = det.family().width_at_border;
  for (const TagObservation& t : det.detect(view(img))) {
    const CubeFace* f = cube.face(t.id);
    ASSERT_NE(f, nullptr);
    const auto ref = refine_corners(view(img), cam, t.corners, cells);
    if (!ref) {
      ++out.refused;
      continue;
    }
    for (std::size_t k = 0; k < 4; ++k) {
      const Eigen::Vector2d truth = cam.project(T * cube.corner_in_cube(*f, static_cast<int>(k)));
      const Eigen::Vector2d det_px(t.corners[k][0], t.corners[k][1]);
      const Eigen::Vector2d e = ref->px[k] - truth;
      out.detector_sq += (det_px - truth).squaredNorm();
      out.refined_sq += e.squaredNorm();
      out.mahalanobis += e.dot(ref->cov[k].inverse() * e);
      ++out.corners;
    }
  }
}

// Views from frontal to 65 degrees, 1-3 faces. Each is turned about the
// optical axis so that no tag edge runs along a pixel row or column: there
// the renderer's 3x3 rays per pixel place an edge only to a third of a
// pixel, and that aliasing, not the refinement, would be measured.
std::vector<Eigen::Isometry3d> views() {
  return {pose({20, -10, 450}, rot(17, {0, 0, 1}) * rot(10, {1, 0, 0})),
          pose({-40, 20, 500}, rot(23, {0, 0, 1}) * rot(40, {0, 1, 0})),
          pose({10, 15, 480}, rot(-19, {0, 0, 1}) * rot(-33, {1, 0, 0}) * rot(45, {0, 1, 0})),
          pose({50, -30, 420}, rot(28, {0, 0, 1}) * rot(65, {0, 1, 0}) * rot(20, {1, 0, 0}))};
}

TEST(CornerRefine, DecimatedCornersBecomeSubPixel) {
  const CubeModel cube = default_cube_model();
  CornerErrors err;
  int i = 0;
  for (const auto& T : views()) {
    RenderOptions o;
    o.noise_sigma = 2.0;
    o.blur_sigma = 0.5;
    o.seed = static_cast<std::uint64_t>(++i);
    measure(cube, CameraModel{}, T, o, err);
  }
  ASSERT_GE(err.corners, 28);  // 7 tags over the four views
  const double det = std::sqrt(err.detector_sq / err.corners);
  const double ref = std::sqrt(err.refined_sq / err.corners);
  const double chi2 = err.mahalanobis / err.corners;
  std::cout << "[corners] " << err.corners << " corners, detector RMS " << det
            << " px, refined RMS " << ref << " px, mean e'C^-1e " << chi2 << " (2 if honest), "
            << err.refused << " tags not refined\n";
  EXPECT_LT(ref, 0.04);
  EXPECT_LT(ref, 0.4 * det);
  // The covariance is what weights the corners in the pose: a mean
  // normalised square error near 2 (two degrees of freedom) says it
  // neither over- nor under-states the error.
  EXPECT_GT(chi2, 0.7);
  EXPECT_LT(chi2, 5.0);
  EXPECT_LE(err.refused, 1);  // the face at 65 degrees: its cells are too narrow
}

TEST(CornerRefine, DistortedLens) {
  const CubeModel cube = default_cube_model();
  CameraModel cam;
  cam.dist = {-0.25, 0.08, 0.001, -0.001, 0.0};
  CornerErrors err;
  RenderOptions o;
  o.noise_sigma = 2.0;
  o.blur_sigma = 0.5;
  // Off the image centre, where the distortion bends the edges most.
  measure(cube, cam, pose({-170, 110, 480}, rot(35, {0, 1, 0}) * rot(-25, {1, 0, 0})), o, err);
  ASSERT_GE(err.corners, 8);
  const double ref = std::sqrt(err.refined_sq / err.corners);
  std::cout << "[corners, distorted lens] refined RMS " << ref << " px, detector RMS "
            << std::sqrt(err.detector_sq / err.corners) << " px\n";
  EXPECT_LT(ref, 0.12);
}

TEST(CornerRefine, CoveredCornerIsPlacedByItsEdges) {
  const CubeModel cube = default_cube_model();
  const CameraModel cam;
  const Renderer r(cube, cam);
  const auto T = pose({0, 0, 450}, rot(12, {0, 1, 0}) * rot(8, {1, 0, 0}));
  const CubeFace* f = cube.face(5);  // -z: the face towards the camera
  ASSERT_NE(f, nullptr);
  const Eigen::Vector2d c0 = cam.project(T * cube.corner_in_cube(*f, 0));
  RenderOptions clear;
  clear.noise_sigma = 2.0;
  clear.blur_sigma = 0.5;
  TagDetector det(cube.family, DetectorSettings{});
  const auto found = det.detect(view(r.render(T, clear)));
  ASSERT_EQ(found.size(), 1u);
  ASSERT_EQ(found[0].id, 5);
  // A finger over corner 0: a 12 px square centred on it; the edges run on
  // outside it. The detector's corners of the clear view seed the refinement
  // (as a detection of the covered frame may not place that corner).
  RenderOptions covered = clear;
  covered.occluders = {
      cv::Rect(static_cast<int>(c0.x()) - 6, static_cast<int>(c0.y()) - 6, 12, 12)};
  const cv::Mat img = r.render(T, covered);
  const auto ref = refine_corners(view(img), cam, found[0].corners, det.family().width_at_border);
  ASSERT_TRUE(ref.has_value());
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector2d truth = cam.project(T * cube.corner_in_cube(*f, static_cast<int>(k)));
    EXPECT_LT((ref->px[k] - truth).norm(), 0.25) << k;
  }
}

TEST(CornerRefine, RefusesWithoutEdges) {
  // A flat image: no edge anywhere near the claimed corners.
  cv::Mat flat(480, 640, CV_8UC1, cv::Scalar(128));
  const std::array<std::array<double, 2>, 4> corners{
      {{300.0, 260.0}, {340.0, 260.0}, {340.0, 220.0}, {300.0, 220.0}}};
  EXPECT_FALSE(refine_corners(view(flat), CameraModel{}, corners, 8).has_value());
}

}  // namespace
}  // namespace wandrec::tracker
