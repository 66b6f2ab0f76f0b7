// V4L2 back end without a device: pixel conversions to luma (YUYV, MJPEG
// made here with libjpeg), option parsing/validation, and the errors of
// opening something that is not a capture device.
#include <gtest/gtest.h>
#include <jpeglib.h>

#include <cstdio>
#include <stdexcept>
#include <thread>
#include <vector>

#include "common/toml_reader.hpp"
#include "drivers/v4l2/pixel_convert.hpp"
#include "drivers/v4l2/v4l2_options.hpp"
#include "drivers/v4l2/v4l2_source.hpp"
#include "tests/support/config_errors.hpp"

using namespace wandrec::drivers;

namespace {

// An RGB test image: smooth gradients, so JPEG at high quality stays close.
std::vector<std::uint8_t> gradient_rgb(int w, int h) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      auto* p = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
      p[0] = static_cast<std::uint8_t>(x * 255 / (w - 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / (h - 1));
      p[2] = static_cast<std::uint8_t>(128);
    }
  }
  return rgb;
}

std::vector<std::uint8_t> encode_jpeg(const std::vector<std::uint8_t>& rgb, int w, int h,
                                      int quality) {
  jpeg_compress_struct c{};
  jpeg_error_mgr err{};
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  unsigned char* mem = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &mem, &size);
  c.image_width = static_cast<JDIMENSION>(w);
  c.image_height = static_cast<JDIMENSION>(h);
  c.input_components = 3;
  c.in_color_space = JCS_RGB;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, quality, TRUE);
  jpeg_start_compress(&c, TRUE);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row =
        const_cast<std::uint8_t*>(&rgb[static_cast<std::size_t>(c.next_scanline) * w * 3]);
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  std::vector<std::uint8_t> out(mem, mem + size);
  jpeg_destroy_compress(&c);
  std::free(mem);
  return out;
}

// Removes every DHT (FFC4) segment, as UVC cameras' MJPEG frames do.
std::vector<std::uint8_t> strip_huffman_tables(const std::vector<std::uint8_t>& j) {
  std::vector<std::uint8_t> out(j.begin(), j.begin() + 2);  // SOI
  std::size_t i = 2;
  while (i + 4 <= j.size() && j[i] == 0xFF && j[i + 1] != 0xDA) {
    const std::size_t len = (static_cast<std::size_t>(j[i + 2]) << 8) | j[i + 3];
    if (j[i + 1] != 0xC4) out.insert(out.end(), j.begin() + i, j.begin() + i + 2 + len);
    i += 2 + len;
  }
  out.insert(out.end(), j.begin() + i, j.end());  // SOS and entropy-coded data
  return out;
}

double luma_of(const std::uint8_t* p) {
  return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

}  // namespace

TEST(PixelConvert, YuyvLumaIsEveryOtherByteWithStrides) {
  const int w = 6, h = 3, src_stride = 16, dst_stride = 8;  // both padded
  std::vector<std::uint8_t> src(src_stride * h, 0xEE);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      src[y * src_stride + 2 * x] = static_cast<std::uint8_t>(10 * y + x);   // Y
      src[y * src_stride + 2 * x + 1] = static_cast<std::uint8_t>(200 + x);  // U/V
    }
  }
  std::vector<std::uint8_t> dst(dst_stride * h, 0x55);
  yuyv_to_gray(src, w, h, src_stride, dst.data(), dst_stride);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) EXPECT_EQ(dst[y * dst_stride + x], 10 * y + x);
    EXPECT_EQ(dst[y * dst_stride + w], 0x55);  // padding untouched
  }
}

TEST(PixelConvert, MjpegDecodesToLumaOfTheImage) {
  const int w = 64, h = 48;
  const auto rgb = gradient_rgb(w, h);
  const auto jpeg = encode_jpeg(rgb, w, h, 95);
  DecodedGray g;
  std::string error;
  ASSERT_TRUE(mjpeg_to_gray(jpeg, g, error)) << error;
  ASSERT_EQ(g.width, w);
  ASSERT_EQ(g.height, h);
  ASSERT_EQ(g.pixels.size(), static_cast<std::size_t>(w * h));
  double max_err = 0;
  for (int i = 0; i < w * h; ++i) {
    max_err = std::max(max_err, std::abs(g.pixels[i] - luma_of(&rgb[i * 3])));
  }
  EXPECT_LT(max_err, 4.0);  // JPEG q95 on a smooth gradient: a few grey levels
}

TEST(PixelConvert, MjpegWithoutHuffmanTablesUsesStandardOnes) {
  const int w = 32, h = 32;
  const auto jpeg = encode_jpeg(gradient_rgb(w, h), w, h, 90);  // standard tables
  const auto uvc = strip_huffman_tables(jpeg);
  ASSERT_LT(uvc.size(), jpeg.size());
  DecodedGray a, b;
  std::string error;
  ASSERT_TRUE(mjpeg_to_gray(jpeg, a, error)) << error;
  ASSERT_TRUE(mjpeg_to_gray(uvc, b, error)) << error;
  EXPECT_EQ(a.pixels, b.pixels);
}

TEST(PixelConvert, DamagedJpegIsRejectedWithAReason) {
  const int w = 32, h = 32;
  const auto jpeg = encode_jpeg(gradient_rgb(w, h), w, h, 90);
  DecodedGray g;
  std::string error;
  std::vector<std::uint8_t> truncated(jpeg.begin(), jpeg.begin() + jpeg.size() / 2);
  EXPECT_FALSE(mjpeg_to_gray(truncated, g, error));
  EXPECT_NE(error.find("JPEG"), std::string::npos);
  std::vector<std::uint8_t> garbage(500, 0x42);
  error.clear();
  EXPECT_FALSE(mjpeg_to_gray(garbage, g, error));
  EXPECT_FALSE(error.empty());
  EXPECT_FALSE(mjpeg_to_gray(std::vector<std::uint8_t>{0xFF, 0xD8}, g, error));
}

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
