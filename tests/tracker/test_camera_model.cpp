// SPDX-License-Identifier: MIT
// Camera model: shipped intrinsics, exact TOML round trip, errors at key and line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/config_errors.hpp"
#include "tracker/camera_model.hpp"

namespace wandrec::tracker {
namespace {

using ::testing::HasSubstr;

CameraModel parse(const std::string& text) {
  toml::table t = parse_toml_text(text, "cam.toml");
  TomlReader r(t, "cam.toml");
  return camera_model_from_toml(r);
}

std::string error_of(const std::string& text) {
  return wandrec::test::config_error_of([&] { parse(text); });
}

const char* kBase = "width = 640\nheight = 480\nfx = 600\nfy = 600\ncx = 319.5\ncy = 239.5\n";

TEST(CameraModel, ShippedVirtualCamera) {
  const CameraModel c =
      load_camera_model(std::string(WANDREC_SOURCE_DIR) + "/config/camera-640x480.toml");
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_DOUBLE_EQ(c.fx, 600.0);
  EXPECT_DOUBLE_EQ(c.cx, 319.5);
  EXPECT_FALSE(c.has_distortion());
  EXPECT_FALSE(c.world_from_camera.has_value());
  // The optical axis hits the principal point; 100 mm right at 1 m is 60 px.
  EXPECT_TRUE(c.project({0, 0, 1000}).isApprox(Eigen::Vector2d(319.5, 239.5)));
  EXPECT_TRUE(c.project({100, 0, 1000}).isApprox(Eigen::Vector2d(379.5, 239.5)));
}

TEST(CameraModel, RoundTripIsExact) {
  CameraModel c;
  c.width = 1280;
  c.height = 720;
  c.fx = 912.345678901234;
  c.fy = 910.1;
  c.cx = 641.3;
  c.cy = 358.77;
  c.dist = {-0.1234567, 0.0456, 1e-4, -2e-4, 0.0012};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(10.5, -200, 1500);
  c.world_from_camera = T;
  const CameraModel r = parse(camera_model_to_toml(c, "made by a test\nsecond line"));
  EXPECT_EQ(r.width, c.width);
  EXPECT_EQ(r.height, c.height);
  EXPECT_EQ(r.fx, c.fx);
  EXPECT_EQ(r.fy, c.fy);
  EXPECT_EQ(r.cx, c.cx);
  EXPECT_EQ(r.cy, c.cy);
  EXPECT_EQ(r.dist, c.dist);
  ASSERT_TRUE(r.world_from_camera.has_value());
  EXPECT_TRUE(r.world_from_camera->isApprox(T, 1e-12));
}

TEST(CameraModel, DistortionMatchesOpenCvModel) {
  CameraModel c = parse(std::string(kBase) + "distortion = [-0.2, 0.05, 0.001, -0.002, 0.01]\n");
  // Closed form for the point (x, y) = (0.3, -0.2) at z = 1.
  const double x = 0.3, y = -0.2, r2 = x * x + y * y;
  const double radial = 1 - 0.2 * r2 + 0.05 * r2 * r2 + 0.01 * r2 * r2 * r2;
  const double xd = x * radial + 2 * 0.001 * x * y + -0.002 * (r2 + 2 * x * x);
  const double yd = y * radial + 0.001 * (r2 + 2 * y * y) + 2 * -0.002 * x * y;
  EXPECT_TRUE(c.project({x, y, 1.0}).isApprox(Eigen::Vector2d(600 * xd + 319.5, 600 * yd + 239.5)));
}

TEST(CameraModel, ErrorsNameKeyAndLine) {
  EXPECT_THAT(error_of("width = 640\nheight = 480\nfx = -600\nfy = 600\ncx = 319.5\ncy = 239.5\n"),
              HasSubstr("cam.toml:3:6: fx: must be > 0"));
  EXPECT_THAT(error_of("width = 640\nheight = 480\nfy = 600\ncx = 319.5\ncy = 239.5\n"),
              HasSubstr("missing key fx"));
  EXPECT_THAT(error_of(std::string(kBase) + "distortion = [0.1, 0.2]\n"), HasSubstr("cam.toml:7:"));
  EXPECT_THAT(error_of(std::string(kBase) + "distortion = [0.1, 0.2]\n"), HasSubstr("distortion"));
  EXPECT_THAT(error_of("width = 640\nheight = 0\nfx = 600\nfy = 600\ncx = 319.5\ncy = 239.5\n"),
              HasSubstr("cam.toml:2:10: height"));
  EXPECT_THAT(error_of(std::string(kBase) + "k1 = 0.1\n"),
              HasSubstr("cam.toml:7:1: k1: unknown key"));
  EXPECT_THAT(
      error_of(std::string(kBase) + "[world_from_camera]\nquaternion = [2.0, 0.0, 0.0, 0.0]\n"),
      HasSubstr("cam.toml:8:"));
  EXPECT_THAT(error_of(std::string(kBase) + "cx = 1000\n"), HasSubstr("cam.toml"));
}

}  // namespace
}  // namespace wandrec::tracker
