// SPDX-License-Identifier: MIT
// HIL probe, libcamera group: runs inside the guest with vimc loaded
// (groups/libcamera.sh). LibcameraFrameSource (wandrec_libcamera, the
// daemon's libcamera path) captures vimc's test picture through libcamera's
// vimc pipeline: frame size and format as configured, luma that shows the
// sensor's vertical colour bars (bright on the left, black on the right),
// timestamps increasing on the monotonic clock.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <mutex>
#include <vector>

#include "tests/hil/hil_util.hpp"

#ifdef HIL_HAVE_LIBCAMERA
#include "drivers/libcamera/libcamera_source.hpp"
#define HIL_LIBCAMERA 1
#endif

namespace {

using namespace std::chrono_literals;
using wandrec::hil::now_ns;

using wandrec::hil::CapturedFrame;
using wandrec::hil::FrameCollector;

double mean(const CapturedFrame& f, int x0, int x1, int y0, int y1) {
  double s = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) s += f.luma[static_cast<std::size_t>(y) * f.width + x];
  return s / ((x1 - x0) * (y1 - y0));
}

class LibcameraVimc : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
#ifndef HIL_LIBCAMERA
    GTEST_SKIP() << "wandrec_libcamera built without libcamera (WANDREC_WITH_LIBCAMERA=OFF)";
#endif
    if (!wandrec::hil::env("WANDREC_HIL_VIMC")) GTEST_SKIP() << "no vimc: not in the HIL guest";
  }
#ifdef HIL_LIBCAMERA
  // vimc's first camera at `width`x`height` in the test's pixel format.
  static wandrec::drivers::LibcameraOptions options(int width, int height) {
    wandrec::drivers::LibcameraOptions o;
    o.index = 0;
    o.width = width;
    o.height = height;
    o.pixel_format = GetParam();
    return o;
  }
#endif
};

TEST_P(LibcameraVimc, FramesHaveTheConfiguredSizeFormatAndIncreasingTimestamps) {
#ifdef HIL_LIBCAMERA
  constexpr int kW = 648, kH = 480;  // vimc scales x3: sides multiples of 6
  wandrec::drivers::LibcameraOptions o = options(kW, kH);
  wandrec::drivers::LibcameraFrameSource src(o);
  FrameCollector sink;
  const std::int64_t t0 = now_ns();
  src.start(sink);
  const bool all = sink.wait_for(8, 60s);
  src.stop();
  const std::int64_t t1 = now_ns();
  const auto frames = sink.take();
  ASSERT_TRUE(all) << "only " << frames.size() << " frames in 60 s";
  const auto n = src.negotiated();
  ASSERT_TRUE(n.has_value());
  std::cout << "negotiated: " << n->describe() << "\n";
  EXPECT_EQ(n->pixel_format, GetParam());
  EXPECT_EQ(n->width, kW);
  EXPECT_EQ(n->height, kH);
  EXPECT_NE(n->camera_id.find("vimc"), std::string::npos) << n->camera_id;
  const auto st = src.stats();
  EXPECT_EQ(st.frames, frames.size());
  EXPECT_EQ(st.errors, 0u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    SCOPED_TRACE("frame " + std::to_string(i));
    EXPECT_EQ(f.format, wandrec::drivers::PixelFormat::Gray8);
    EXPECT_EQ(f.width, kW);
    EXPECT_EQ(f.height, kH);
    ASSERT_TRUE(f.size_ok) << "stride " << f.stride << ": data shorter than the frame";
    EXPECT_GE(f.timestamp_ns, t0);
    EXPECT_LE(f.timestamp_ns, t1);
    if (i > 0) {
      EXPECT_GT(f.timestamp_ns, frames[i - 1].timestamp_ns);
      EXPECT_GT(f.sequence, frames[i - 1].sequence);
    }
  }
  // vimc's sensor shows 8 vertical 75 % colour bars, white, yellow, cyan,
  // green, magenta, red, blue, black: their luma falls from left to right
  // (R and B swapped would put cyan above yellow), and the lower half, under
  // the sensor's text overlay, is uniform down each bar.
  const auto& f = frames.back();
  if (!wandrec::hil::results_dir().empty()) {  // for a look at what came out
    std::ofstream pgm(wandrec::hil::results_dir() + "/vimc-" + GetParam() + ".pgm",
                      std::ios::binary);
    pgm << "P5\n" << f.width << " " << f.height << "\n255\n";
    pgm.write(reinterpret_cast<const char*>(f.luma.data()),
              static_cast<std::streamsize>(f.luma.size()));
  }
  const int bar = kW / 8;
  std::vector<double> bars;
  for (int b = 0; b < 8; ++b) {
    const int x0 = b * bar + bar / 4, x1 = b * bar + bar * 3 / 4;
    bars.push_back(mean(f, x0, x1, kH * 6 / 10, kH));
    EXPECT_NEAR(mean(f, x0, x1, kH * 6 / 10, kH * 8 / 10), mean(f, x0, x1, kH * 8 / 10, kH), 3.0)
        << "bar " << b << " is not uniform downwards";
  }
  std::cout << "bar luma:";
  for (double v : bars) std::cout << " " << v;
  std::cout << "\n";
  for (int b = 0; b + 1 < 8; ++b)
    EXPECT_GT(bars[b], bars[b + 1] + 5) << "bars " << b << ", " << b + 1;
  EXPECT_GT(bars[0], bars[7] + 120);
#endif
}

// vimc scales by 3, so libcamera adjusts 640x480 to 636x480: start()
// refuses the adjusted size (the camera model is calibrated for one size)
// and names it.
TEST_P(LibcameraVimc, AdjustedSizeIsRefusedAtStart) {
#ifdef HIL_LIBCAMERA
  wandrec::drivers::LibcameraOptions o = options(640, 480);
  wandrec::drivers::LibcameraFrameSource src(o);
  FrameCollector sink;
  try {
    src.start(sink);
    src.stop();
    ADD_FAILURE() << "start() accepted 640x480 on vimc: " << src.describe();
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("asked 640x480, the camera offers 636x480 instead"), std::string::npos) << m;
  }
  EXPECT_FALSE(sink.wait_for(1, 200ms)) << "frames came from a refused configuration";
  // the camera was released: a size vimc takes as it is starts afterwards
  o.width = 648;
  wandrec::drivers::LibcameraFrameSource again(o);
  EXPECT_NO_THROW(again.start(sink));
  EXPECT_TRUE(sink.wait_for(1, 60s));
  again.stop();
#endif
}

// Controls from config that vimc's pipeline does not offer (exposure time,
// analogue gain, frame duration limits) are logged and left to the camera:
// capture starts and runs all the same.
TEST_P(LibcameraVimc, ControlsTheCameraLacksDoNotStopCapture) {
#ifdef HIL_LIBCAMERA
  wandrec::drivers::LibcameraOptions o = options(648, 480);
  o.exposure_us = 8000;
  o.analogue_gain = 2.0;
  o.frame_duration_us = std::pair<std::int64_t, std::int64_t>{20000, 40000};
  wandrec::drivers::LibcameraFrameSource src(o);
  FrameCollector sink;
  ASSERT_NO_THROW(src.start(sink));
  EXPECT_TRUE(sink.wait_for(3, 60s));
  src.stop();
  EXPECT_EQ(src.stats().errors, 0u);
#endif
}

INSTANTIATE_TEST_SUITE_P(Formats, LibcameraVimc, ::testing::Values("BGR888", "RGB888"));

}  // namespace
