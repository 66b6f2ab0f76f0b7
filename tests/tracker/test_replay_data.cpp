// SPDX-License-Identifier: MIT
// The committed replay data (data/replay/crescent, made by
// scripts/make-replay-data): frames and ground truth agree, and the tracker
// follows the motion on a subset of the frames.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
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

// A frame image in its own pixels: grey as Gray8, colour as Bgr24 with the
// file's bytes, which to_luma weighs as (77R + 150G + 29B + 128) >> 8.
TEST(FrameImage, GreyAndColourFilesKeepTheirPixels) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::path(WANDREC_BINARY_DIR) / "test-tmp" / ("frame-image-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  cv::Mat colour(2, 3, CV_8UC3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) colour.at<cv::Vec3b>(y, x) = cv::Vec3b(40 * x, 100 + y, 200 - x);
  ASSERT_TRUE(cv::imwrite((dir / "colour.png").string(), colour));
  ASSERT_TRUE(cv::imwrite((dir / "grey.png").string(), cv::Mat(2, 3, CV_8UC1, cv::Scalar(77))));

  const drivers::Frame c = drivers::read_frame_image(dir / "colour.png");
  ASSERT_EQ(c.format, drivers::PixelFormat::Bgr24);
  ASSERT_EQ(c.width, 3);
  ASSERT_EQ(c.height, 2);
  drivers::BufferPool pool;
  const drivers::Frame luma = drivers::to_luma(c, pool);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      const std::uint8_t* p = c.data.data() + y * c.stride + 3 * x;
      EXPECT_EQ(p[0], 40 * x);
      EXPECT_EQ(p[1], 100 + y);
      EXPECT_EQ(p[2], 200 - x);
      EXPECT_EQ(luma.data[static_cast<std::size_t>(y * 3 + x)],
                (77 * (200 - x) + 150 * (100 + y) + 29 * 40 * x + 128) >> 8)
          << x << "," << y;
    }
  }
  const drivers::Frame g = drivers::read_frame_image(dir / "grey.png");
  EXPECT_EQ(g.format, drivers::PixelFormat::Gray8);
  EXPECT_EQ(g.data[4], 77);
  fs::remove_all(dir);
}

// An image that cannot be a frame is an input error naming its file.
TEST(FrameImage, UnreadableOrDeepImageIsAnInputErrorNamingTheFile) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::path(WANDREC_BINARY_DIR) / "test-tmp" / ("frame-image-bad-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "garbage.png") << "not an image";
  ASSERT_TRUE(cv::imwrite((dir / "deep.png").string(), cv::Mat(4, 4, CV_16UC1, cv::Scalar(1000))));
  for (const char* name : {"garbage.png", "deep.png", "missing.png"}) {
    const fs::path file = dir / name;
    try {
      drivers::read_frame_image(file);
      ADD_FAILURE() << name << " read";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), file.string()) << e.what();
      EXPECT_EQ(e.line(), 0u) << e.what();
    }
  }
  fs::remove_all(dir);
}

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
