// SPDX-License-Identifier: MIT
// The committed replay data (data/replay/crescent, made by
// scripts/make-replay-data): frames and ground truth agree, and the tracker
// follows the motion on a subset of the frames (reading one image:
// tests/daemon/test_frame_image.cpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>
#include <set>

#include "common/input_error.hpp"
#include "drivers/buffer_pool.hpp"
#include "drivers/luma.hpp"
#include "drivers/replay/frame_image.hpp"
#include "drivers/replay/frame_list.hpp"
#include "pipeline/io/csv.hpp"
#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::tracker {
namespace {

const std::string kDir = std::string(WANDREC_SOURCE_DIR) + "/data/replay/crescent";

TEST(ReplayData, CrescentFramesMatchGroundTruth) {
  const auto frames = drivers::read_frame_list(kDir);
  const auto truth = pipeline::read_samples_csv(kDir + "/poses.csv");
  ASSERT_EQ(frames.size(), truth.size());
  ASSERT_GE(frames.size(), 150u);
  EXPECT_NEAR(truth.back().t - truth.front().t, 5.5, 0.1);
  const CubeModel cube =
      load_cube_model(std::string(WANDREC_SOURCE_DIR) + "/config/cube-50mm.toml");
  const CameraModel cam =
      load_camera_model(std::string(WANDREC_SOURCE_DIR) + "/config/camera-640x480.toml");
  CubeTracker tr(cube, cam, DetectorSettings{});
  drivers::BufferPool pool;
  double sq = 0.0, worst = 0.0;
  int n = 0, tested = 0;
  std::set<int> faces_seen;
  for (std::size_t i = 0; i < frames.size(); i += 6) {
    EXPECT_DOUBLE_EQ(frames[i].t, truth[i].t);
    EXPECT_GE(truth[i].p.z(), 400.0);
    EXPECT_LE(truth[i].p.z(), 600.0);
    ++tested;
    const drivers::Frame im = drivers::to_luma(drivers::read_frame_image(frames[i].file), pool);
    const auto p = tr.track(GrayImage{im.data.data(), im.width, im.height, im.stride}, frames[i].t);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = truth[i].q.toRotationMatrix();
    T.translation() = truth[i].p;
    for (const auto& f : cube.faces) {
      if ((T.linear() * f.normal).dot(T * (f.normal * 25.0)) < 0.0) faces_seen.insert(f.id);
    }
    if (!p) continue;
    ++n;
    const double e = (p->sample.p - truth[i].p).norm();
    sq += e * e;
    worst = std::max(worst, e);
    EXPECT_LT(testing::angle_deg(p->sample.q, truth[i].q), 2.0) << i;
  }
  std::cout << "[replay] " << n << "/" << tested << " frames tracked, RMS " << std::sqrt(sq / n)
            << " mm, max " << worst << " mm, faces shown " << faces_seen.size() << "\n";
  EXPECT_GE(n, tested - 1);
  EXPECT_LT(std::sqrt(sq / n), 1.0);
  EXPECT_LT(worst, 3.0);
  EXPECT_GE(faces_seen.size(), 4u);
}

}  // namespace
}  // namespace wandrec::tracker
