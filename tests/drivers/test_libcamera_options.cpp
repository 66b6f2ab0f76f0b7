// SPDX-License-Identifier: MIT
// libcamera back end without a camera: option parsing and validation, and a
// named error (not a crash) when the camera asked for does not exist.
#include <gtest/gtest.h>

#include <any>
#include <memory>
#include <stdexcept>

#include "common/toml_reader.hpp"
#include "drivers/libcamera/libcamera_options.hpp"
#include "drivers/registry.hpp"
#include "tests/support/config_errors.hpp"
#include "tests/support/skip.hpp"

using namespace wandrec::drivers;

TEST(LibcameraOptions, FromToml) {
  auto t = wandrec::parse_toml_text(R"([camera.libcamera]
camera_id = "/base/platform/vimc.0/sensor"
width = 1024
height = 768
pixel_format = "RGB888"
exposure_us = 8000
analogue_gain = 2.5
frame_duration_us = [33333, 33333]
)",
                                    "c.toml");
  wandrec::TomlReader root(t, "c.toml");
  auto cam = root.table("camera");
  auto lcam = cam->table("libcamera");
  auto o = libcamera_options_from_toml(*lcam);
  EXPECT_EQ(o.camera_id, "/base/platform/vimc.0/sensor");
  EXPECT_EQ(o.width, 1024);
  EXPECT_EQ(o.pixel_format, "RGB888");
  EXPECT_EQ(o.exposure_us.value_or(0), 8000);
  EXPECT_DOUBLE_EQ(o.analogue_gain.value_or(0), 2.5);
  ASSERT_TRUE(o.frame_duration_us);
  EXPECT_EQ(o.frame_duration_us->first, 33333);
  EXPECT_NO_THROW(o.validate());
}

TEST(LibcameraOptions, BadValuesNameKeyAndPlace) {
  auto expect_error = [](const char* text, const char* needle) {
    auto t = wandrec::parse_toml_text(text, "x.toml");
    wandrec::TomlReader root(t, "x.toml");
    auto l = root.table("libcamera");
    const std::string e = wandrec::test::config_error_of([&] { libcamera_options_from_toml(*l); });
    EXPECT_NE(e.find(needle), std::string::npos) << e << " (for " << text << ")";
  };
  expect_error("[libcamera]\npixel_format = \"MJPEG\"\n", "x.toml:2:16: libcamera.pixel_format");
  expect_error("[libcamera]\nframe_duration_us = [5]\n", "expected 2 numbers");
  expect_error("[libcamera]\nframe_duration_us = [40000, 30000]\n", "0 < min <= max");
  expect_error("[libcamera]\nanalogue_gain = 0.5\n", "libcamera.analogue_gain: must be 1..64");
  expect_error("[libcamera]\ncamera_id = \"a\"\nindex = 1\n", "not both");
  expect_error("[libcamera]\nexposure = 1\n", "exposure");
}

TEST(LibcameraOptions, Validate) {
  LibcameraOptions o;
  EXPECT_NO_THROW(o.validate());
  o.pixel_format = "XRGB8888";
  EXPECT_THROW(o.validate(), std::invalid_argument);
  EXPECT_TRUE(libcamera_format_supported("NV12"));
  EXPECT_FALSE(libcamera_format_supported("nv12"));
}

// Through the registry, as the daemon makes it: a build without libcamera
// lists the back end without a factory.
TEST(LibcameraSource, MissingCameraIsANamedError) {
  const CameraBackend* b = find_backend(registry().cameras, "libcamera");
  ASSERT_NE(b, nullptr);
  if (!b->built_in()) WANDREC_SKIP_UNLESS_CI("wandrec_libcamera built without libcamera");
  LibcameraOptions o;
  o.camera_id = "/no/such/camera";
  SourceContext ctx;
  const std::unique_ptr<FrameSource> src = b->make(std::any(o), ctx);
  struct NullSink : FrameSink {
    void push_frame(const Frame&) override {}
  } sink;
  try {
    src->start(sink);
    FAIL() << "started a camera that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no camera '/no/such/camera'"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(src->stats().frames, 0u);
  src->stop();
}
