// SPDX-License-Identifier: MIT
// V4L2 back end without a device: option parsing/validation, fourcc names,
// and the errors of opening something that is not a capture device.
#include <gtest/gtest.h>

#include <stdexcept>
#include <thread>

#include "common/toml_reader.hpp"
#include "drivers/v4l2/v4l2_options.hpp"
#include "drivers/v4l2/v4l2_source.hpp"
#include "tests/support/config_errors.hpp"

using namespace wandrec::drivers;

TEST(V4l2Options, FromTomlAndDefaults) {
  auto t = wandrec::parse_toml_text(R"([camera.v4l2]
device = "usb-Cam_123-video-index0"
format = "MJPG"
width = 1280
height = 720
fps = 60
exposure_us = 2000
gain = 12
)",
                                    "c.toml");
  wandrec::TomlReader root(t, "c.toml");
  auto cam = root.table("camera");
  auto v = cam->table("v4l2");
  V4l2Options o = v4l2_options_from_toml(*v);
  EXPECT_EQ(o.device_path(), "/dev/v4l/by-id/usb-Cam_123-video-index0");
  EXPECT_EQ(o.format, PixelFormat::Mjpeg);
  EXPECT_EQ(o.width, 1280);
  EXPECT_EQ(o.height, 720);
  EXPECT_EQ(o.fps, 60);
  EXPECT_EQ(o.exposure_us.value_or(0), 2000);
  EXPECT_EQ(o.gain.value_or(0), 12);
  EXPECT_EQ(o.buffer_count(), static_cast<int>(std::thread::hardware_concurrency()) + 1);
  EXPECT_NO_THROW(o.validate());
  V4l2Options d;
  EXPECT_EQ(d.device_path(), "/dev/video0");
  EXPECT_FALSE(d.exposure_us.has_value());
}

TEST(V4l2Options, BadValuesNameKeyAndPlace) {
  auto expect_error = [](const char* text, const char* needle) {
    auto t = wandrec::parse_toml_text(text, "x.toml");
    wandrec::TomlReader root(t, "x.toml");
    auto v = root.table("v4l2");
    const std::string e = wandrec::test::config_error_of([&] { v4l2_options_from_toml(*v); });
    EXPECT_NE(e.find(needle), std::string::npos) << e << " (for " << text << ")";
  };
  expect_error("[v4l2]\nformat = \"RGB3\"\n", "x.toml:2:10: v4l2.format: unknown pixel format");
  expect_error("[v4l2]\nwidth = 4\n", "v4l2.width: must be 16..8192 (got 4)");
  expect_error("[v4l2]\nbuffers = 99\n", "v4l2.buffers");
  expect_error("[v4l2]\nexposure_us = 0\n", "v4l2.exposure_us");
  expect_error("[v4l2]\nfsp = 30\n", "fsp");
  expect_error("[v4l2]\nfps = \"fast\"\n", "v4l2.fps: expected an integer");
}

TEST(V4l2Options, FourccNames) {
  EXPECT_EQ(fourcc_to_string(fourcc_of(PixelFormat::Yuyv)), "YUYV");
  EXPECT_EQ(fourcc_to_string(fourcc_of(PixelFormat::Mjpeg)), "MJPG");
  EXPECT_EQ(fourcc_to_string(fourcc_of(PixelFormat::Nv12)), "NV12");
  EXPECT_EQ(fourcc_to_string(fourcc_of(PixelFormat::Gray8)), "GREY");
  EXPECT_EQ(v4l2_format_from_string("MJPEG"), PixelFormat::Mjpeg);
  EXPECT_THROW(v4l2_format_from_string("grey"), std::invalid_argument);
  V4l2Options o;
  o.format = PixelFormat::Rgb24;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

TEST(V4l2Source, NonDevicesGiveNamedErrorsNotCrashes) {
  V4l2Options o;
  o.device = "/nonexistent/video9";
  try {
    V4l2FrameSource::probe(o);
    FAIL();
  } catch (const V4l2Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/video9: cannot open"), std::string::npos);
    EXPECT_EQ(e.errnum(), ENOENT);
  }
  o.device = "/dev/null";
  try {
    V4l2FrameSource::probe(o);
    FAIL();
  } catch (const V4l2Error& e) {
    EXPECT_NE(std::string(e.what()).find("not a V4L2 device"), std::string::npos) << e.what();
  }
  V4l2FrameSource src(o);
  struct NullSink : wandrec::drivers::FrameSink {
    void push_frame(const Frame&) override {}
  } sink;
  EXPECT_THROW(src.start(sink), V4l2Error);
  EXPECT_EQ(src.stats().frames, 0u);
  src.stop();  // harmless when never started
}
