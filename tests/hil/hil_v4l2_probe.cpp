// SPDX-License-Identifier: MIT
// HIL probe, vivid group: runs inside the guest. Frames written to vivid's
// video output (loop_video=1) come back on its capture device; they are
// captured through V4l2FrameSource (wandrec_v4l2, the daemon's V4L2 path)
// and compared byte for byte with what was written. Timestamps, sequence
// numbers and the drop count are checked against vivid's own clock (it
// numbers frames by elapsed frame periods, see expect_drops).
#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include "drivers/v4l2/v4l2_source.hpp"
#include "tests/hil/hil_util.hpp"
#include "tests/hil/vivid_output.hpp"
#include "tracker/camera_model.hpp"
#include "tracker/cube_model.hpp"
#include "tracker/cube_tracker.hpp"

namespace {

using namespace std::chrono_literals;
using wandrec::hil::now_ns;

constexpr int kWidth = 1280;  // vivid's HDMI input and output default to 720p60
constexpr int kHeight = 720;
constexpr int kPatterns = 5;
constexpr std::size_t kWarmup = 3;  // first captured frames may predate the loop

// Distinct incompressible luma patterns, one per written frame.
std::vector<std::vector<std::uint8_t>> luma_patterns() {
  std::vector<std::vector<std::uint8_t>> out;
  std::mt19937 rng(1234);
  for (int k = 0; k < kPatterns; ++k) {
    std::vector<std::uint8_t> p(static_cast<std::size_t>(kWidth) * kHeight);
    for (auto& v : p) v = static_cast<std::uint8_t>(rng() & 0xff);
    out.push_back(std::move(p));
  }
  return out;
}

using wandrec::hil::CapturedFrame;
using wandrec::hil::FrameCollector;

class VividLoopback : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto cap = wandrec::hil::env("WANDREC_HIL_VIVID_CAPTURE");
    const auto out = wandrec::hil::env("WANDREC_HIL_VIVID_OUTPUT");
    if (!cap || !out) GTEST_SKIP() << "vivid devices not given: not in the HIL guest";
    capture_ = *cap;
    output_ = *out;
    wandrec::hil::set_control_by_name(capture_, "Loop Video", 1);
    wandrec::hil::set_control_by_name(capture_, "OSD Text Mode", 2);  // no text over the picture
  }

  // Capture options for vivid's capture device at the loopback size.
  wandrec::drivers::V4l2Options options(wandrec::drivers::PixelFormat format) const {
    wandrec::drivers::V4l2Options o;
    o.device = capture_;
    o.format = format;
    o.width = kWidth;
    o.height = kHeight;
    return o;
  }

  // Writes `frames` (in the output's `fourcc`) and captures `count` frames in
  // `format` through V4l2FrameSource with `buffers` mmap buffers.
  struct Run {
    std::vector<CapturedFrame> frames;
    wandrec::drivers::SourceStats stats;
    std::int64_t t_start = 0, t_end = 0;
    double fps = 0;
    std::string negotiated;
  };
  Run run(std::uint32_t fourcc, wandrec::drivers::PixelFormat format,
          const std::vector<std::vector<std::uint8_t>>& frames, std::size_t count, int buffers,
          FrameCollector& sink) {
    Run r;
    wandrec::hil::VividOutput out(output_, kWidth, kHeight, fourcc);
    out.start(frames);
    EXPECT_TRUE(wandrec::hil::wait_until([&] { return out.frames_written() >= 2; }, 10s))
        << "vivid output never consumed a buffer: " << out.error();
    wandrec::drivers::V4l2Options o = options(format);
    o.fps = 0;
    o.buffers = buffers;
    wandrec::drivers::V4l2FrameSource src(o);
    r.t_start = now_ns();
    src.start(sink);
    const bool all = sink.wait_for(count, 60s);
    src.stop();
    r.t_end = now_ns();
    r.stats = src.stats();
    if (auto n = src.negotiated()) {
      r.fps = n->fps;
      r.negotiated = n->describe();
      EXPECT_EQ(n->driver, "vivid");
      EXPECT_EQ(n->width, kWidth);
      EXPECT_EQ(n->height, kHeight);
      EXPECT_EQ(n->format, format);
      EXPECT_TRUE(n->monotonic_timestamps);
    } else {
      ADD_FAILURE() << "no negotiated format after start()";
    }
    out.stop();
    EXPECT_EQ(out.error(), "");
    r.frames = sink.take();
    EXPECT_TRUE(all) << "only " << r.frames.size() << " of " << count << " frames in 60 s";
    return r;
  }

  // Every frame after the warm-up must be one of the written luma patterns.
  // Index of the pattern `f` equals byte for byte, or -1.
  static int which(const CapturedFrame& f, const std::vector<std::vector<std::uint8_t>>& luma) {
    for (std::size_t k = 0; k < luma.size(); ++k)
      if (f.luma == luma[k]) return static_cast<int>(k);
    return -1;
  }

  static void expect_loopback(const std::vector<CapturedFrame>& frames,
                              const std::vector<std::vector<std::uint8_t>>& luma) {
    ASSERT_GT(frames.size(), kWarmup + 5);
    std::set<int> seen;
    for (std::size_t i = kWarmup; i < frames.size(); ++i) {
      const auto& f = frames[i];
      ASSERT_EQ(f.format, wandrec::drivers::PixelFormat::Gray8) << "frame " << i;
      ASSERT_EQ(f.width, kWidth);
      ASSERT_EQ(f.height, kHeight);
      int match = -1;
      for (int k = 0; k < kPatterns && match < 0; ++k)
        if (f.luma == luma[static_cast<std::size_t>(k)]) match = k;
      if (match < 0) {
        // how far off: the best pattern's count of differing bytes
        std::size_t best = f.luma.size();
        for (const auto& p : luma) {
          std::size_t d = 0;
          for (std::size_t j = 0; j < p.size() && j < f.luma.size(); ++j) d += p[j] != f.luma[j];
          best = std::min(best, d);
        }
        ADD_FAILURE() << "captured frame " << i << " is none of the written frames (" << best
                      << " of " << f.luma.size() << " bytes differ from the closest)";
      }
      seen.insert(match);
    }
    EXPECT_GE(seen.size(), 2u) << "the capture did not follow the changing output";
  }

  static void expect_clock(const Run& r) {
    ASSERT_FALSE(r.frames.empty());
    const auto slack = static_cast<std::int64_t>(r.fps > 0 ? 1.5e9 / r.fps : 5e7);
    for (std::size_t i = 0; i < r.frames.size(); ++i) {
      const auto& f = r.frames[i];
      EXPECT_GE(f.timestamp_ns, r.t_start - 1'000'000'000) << "frame " << i << " stamped too early";
      // vivid computes a stamp from its frame count and period, not from
      // when it filled the buffer: ahead of the clock by up to a period
      // when its thread runs late under emulation
      EXPECT_LE(f.timestamp_ns, r.t_end + slack) << "frame " << i << " stamped in the future";
      if (i > 0) {
        EXPECT_GT(f.timestamp_ns, r.frames[i - 1].timestamp_ns) << "frame " << i;
        EXPECT_GT(f.sequence, r.frames[i - 1].sequence) << "frame " << i;
      }
    }
    // Every frame the driver skipped is a gap in Frame::sequence (frame.hpp).
    const std::uint64_t span = r.frames.back().sequence - r.frames.front().sequence + 1;
    EXPECT_EQ(span - r.frames.size(), r.stats.dropped);
  }

  // vivid numbers its frames by wall-clock ticks of the frame period and
  // stamps a buffer when it fills it (ktime, a few ms of jitter under
  // emulation, more on a busy host): frames between the first and last delivered one = elapsed
  // periods + 1, and those not delivered are the drops.
  static void expect_drops(const Run& r) {
    ASSERT_GT(r.fps, 0.0) << "frame rate unknown: " << r.negotiated;
    ASSERT_GE(r.frames.size(), 2u);
    const double periods =
        static_cast<double>(r.frames.back().timestamp_ns - r.frames.front().timestamp_ns) * r.fps /
        1e9;
    const double expected = periods + 1.0 - static_cast<double>(r.frames.size());
    // within 1.5 frames: under load the fill stamps of the first and last
    // frame can each be late by most of a period
    EXPECT_NEAR(static_cast<double>(r.stats.dropped), expected, 1.5)
        << r.frames.size() << " frames over " << periods << " periods";
  }

  std::string capture_, output_;
};

// A size the driver will not deliver is refused at start, naming what it
// offers: the camera model is calibrated for one size.
TEST_F(VividLoopback, SizeTheDriverAdjustsIsRefusedAtStart) {
  // the first of these sizes the driver itself says it would change (with
  // ccs_cap_mode=0, vivid.sh, it gives only its source size)
  std::optional<std::pair<int, int>> asked, offered;
  for (auto [w, h] : {std::pair{640, 480}, std::pair{1281, 721}, std::pair{8192, 8192}}) {
    const auto got = wandrec::hil::try_capture_size(capture_, V4L2_PIX_FMT_GREY, w, h);
    if (got != std::pair{w, h}) {
      asked = std::pair{w, h};
      offered = got;
      break;
    }
  }
  ASSERT_TRUE(asked) << "vivid takes every size tried as it is";
  const auto size = [](std::pair<int, int> s) {
    return std::to_string(s.first) + "x" + std::to_string(s.second);
  };
  wandrec::drivers::V4l2Options o = options(wandrec::drivers::PixelFormat::Gray8);
  o.width = asked->first;
  o.height = asked->second;
  wandrec::drivers::V4l2FrameSource src(o);
  FrameCollector sink;
  try {
    src.start(sink);
    src.stop();
    ADD_FAILURE() << "start() accepted " << size(*asked) << ": " << src.describe();
  } catch (const wandrec::drivers::V4l2Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(capture_), std::string::npos) << m;
    EXPECT_NE(m.find("asked " + size(*asked) + ", the driver offers " + size(*offered)),
              std::string::npos)
        << m;
    EXPECT_NE(m.find("camera.v4l2.width/height"), std::string::npos) << m;
  }
  EXPECT_EQ(sink.take().size(), 0u);
}

// An unplugged camera: vivid's "Disconnect" control unregisters its nodes
// (every ioctl then fails with ENODEV) until the last open handle is
// closed, when it registers them again. The source must count the loss,
// close, reopen with backoff and capture on, numbering frames on.
TEST_F(VividLoopback, UnpluggedDeviceIsReopenedAndCaptureGoesOn) {
  wandrec::drivers::V4l2Options o = options(wandrec::drivers::PixelFormat::Gray8);
  o.reopen_min_ms = 50;
  o.reopen_max_ms = 400;
  wandrec::drivers::V4l2FrameSource src(o);
  FrameCollector sink;
  src.start(sink);
  ASSERT_TRUE(sink.wait_for(5, 30s)) << "no frames before the unplug";
  const std::size_t before = src.stats().frames;
  EXPECT_EQ(src.stats().errors, 0u);
  wandrec::hil::set_control_by_name(capture_, "Disconnect", 1);
  const bool lost = wandrec::hil::wait_until([&] { return src.stats().errors >= 1; }, 30s);
  const std::size_t at_loss = src.stats().frames;
  const bool resumed = lost && sink.wait_for(at_loss + 10, 60s);
  src.stop();
  EXPECT_TRUE(lost) << "the unplug was not noticed (" << src.stats().frames << " frames)";
  EXPECT_TRUE(resumed) << "capture did not resume after the reopen (" << src.stats().frames
                       << " frames, " << at_loss << " at the loss)";
  EXPECT_GE(at_loss, before);
  const auto frames = sink.take();
  for (std::size_t i = 1; i < frames.size(); ++i) {
    EXPECT_GT(frames[i].sequence, frames[i - 1].sequence) << "frame " << i;
    EXPECT_GT(frames[i].timestamp_ns, frames[i - 1].timestamp_ns) << "frame " << i;
  }
  std::cout << frames.size() << " frames, " << src.stats().errors << " device error(s), " << at_loss
            << " frames before the loss\n";
}

// Controls from config reach the device: a manual gain switches autogain
// off and sets the gain; an exposure vivid has no control for is left as it
// is (logged) and capture starts all the same.
TEST_F(VividLoopback, GainFromConfigIsSetOnTheDevice) {
  wandrec::drivers::V4l2Options o = options(wandrec::drivers::PixelFormat::Gray8);
  o.gain = 42;
  o.exposure_us = 8000;
  wandrec::drivers::V4l2FrameSource src(o);
  FrameCollector sink;
  src.start(sink);
  EXPECT_TRUE(sink.wait_for(3, 30s)) << "no frames with the controls set";
  EXPECT_EQ(wandrec::hil::get_control(capture_, V4L2_CID_AUTOGAIN), 0);
  EXPECT_EQ(wandrec::hil::get_control(capture_, V4L2_CID_GAIN), 42);
  src.stop();
  EXPECT_EQ(src.stats().errors, 0u);
}

TEST_F(VividLoopback, GreyFramesComeBackByteForByte) {
  const auto luma = luma_patterns();
  FrameCollector sink;
  const Run r = run(V4L2_PIX_FMT_GREY, wandrec::drivers::PixelFormat::Gray8, luma, 20, 4, sink);
  std::cout << "negotiated: " << r.negotiated << ", " << r.frames.size() << " frames, "
            << r.stats.dropped << " dropped\n";
  expect_loopback(r.frames, luma);
  expect_clock(r);
  expect_drops(r);
  EXPECT_EQ(r.stats.frames, r.frames.size());
  EXPECT_EQ(r.stats.errors, 0u);
}

TEST_F(VividLoopback, YuyvLumaMatchesTheWrittenY) {
  const auto luma = luma_patterns();
  std::vector<std::vector<std::uint8_t>> yuyv;
  std::mt19937 rng(99);
  for (const auto& y : luma) {
    std::vector<std::uint8_t> f(y.size() * 2);
    for (std::size_t i = 0; i < y.size(); ++i) {
      f[2 * i] = y[i];
      f[2 * i + 1] = static_cast<std::uint8_t>(rng() & 0xff);  // chroma must not leak into luma
    }
    yuyv.push_back(std::move(f));
  }
  FrameCollector sink;
  const Run r = run(V4L2_PIX_FMT_YUYV, wandrec::drivers::PixelFormat::Yuyv, yuyv, 20, 4, sink);
  expect_loopback(r.frames, luma);
  expect_clock(r);
  EXPECT_EQ(r.stats.errors, 0u);
}

// NV12: the frame handed on is the luma plane itself (no copy); the
// interleaved chroma plane after it must not leak into it.
TEST_F(VividLoopback, Nv12LumaPlaneMatchesTheWrittenY) {
  const auto luma = luma_patterns();
  std::vector<std::vector<std::uint8_t>> nv12;
  std::mt19937 rng(7);
  for (const auto& y : luma) {
    std::vector<std::uint8_t> f(y);
    f.resize(y.size() * 3 / 2);
    for (std::size_t i = y.size(); i < f.size(); ++i) f[i] = static_cast<std::uint8_t>(rng());
    nv12.push_back(std::move(f));
  }
  FrameCollector sink;
  const Run r = run(V4L2_PIX_FMT_NV12, wandrec::drivers::PixelFormat::Nv12, nv12, 20, 4, sink);
  expect_loopback(r.frames, luma);
  expect_clock(r);
  EXPECT_EQ(r.stats.errors, 0u);
}

TEST_F(VividLoopback, DropsCountedAsTheDriverSkipsFrames) {
  const auto luma = luma_patterns();
  FrameCollector sink(4, 120ms);  // two buffers, a sink that stalls for ~7 frame periods
  const Run r = run(V4L2_PIX_FMT_GREY, wandrec::drivers::PixelFormat::Gray8, luma, 24, 2, sink);
  std::cout << r.frames.size() << " frames at " << r.fps << " fps, " << r.stats.dropped
            << " dropped\n";
  EXPECT_GE(r.stats.dropped, 3u) << "the stalling sink caused (almost) no drop";
  expect_drops(r);
  expect_clock(r);
}

// Frames of the marker cube rendered by `wandrec render` (the CLI, run in the
// guest from the build tree) at known poses go through vivid and
// V4l2FrameSource; the tracker's poses from the captured frames must match
// the rendered ground truth.
TEST_F(VividLoopback, TrackedPosesMatchTheRenderedGroundTruth) {
  namespace tr = wandrec::tracker;
  namespace fs = std::filesystem;
  // Accuracy bound for a noise-free 1280x720 view of a 50 mm cube at 35-45 cm.
  constexpr double kMaxPositionMm = 3.0;
  constexpr double kMaxAngleDeg = 1.5;
  const fs::path work = "/tmp/wandrec-render";  // the guest's own /tmp
  fs::remove_all(work);
  fs::create_directories(work);
  {
    std::ofstream c(work / "camera.toml");
    c << "width = " << kWidth << "\nheight = " << kHeight
      << "\nfx = 1000.0\nfy = 1000.0\ncx = " << (kWidth - 1) / 2.0
      << "\ncy = " << (kHeight - 1) / 2.0 << "\n";
  }
  auto pose = [](double x, double y, double z, double deg, Eigen::Vector3d axis) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, z);
    return T;
  };
  const std::vector<Eigen::Isometry3d> truth = {
      pose(0, 0, 380, 35, {1, 1, 0}), pose(-60, 25, 420, -30, {0.2, 1, 0.3}),
      pose(50, -30, 360, 50, {1, -0.5, 0.2}), pose(20, 40, 450, 120, {0.3, 0.8, 1})};
  {
    std::ofstream t(work / "poses.csv");
    t.precision(17);
    t << "t,x,y,z,qw,qx,qy,qz\n";
    for (std::size_t i = 0; i < truth.size(); ++i) {
      const Eigen::Vector3d p = truth[i].translation();
      const Eigen::Quaterniond q(truth[i].linear());
      t << 0.1 * static_cast<double>(i) << "," << p.x() << "," << p.y() << "," << p.z() << ","
        << q.w() << "," << q.x() << "," << q.y() << "," << q.z() << "\n";
    }
  }
  const std::string cube_file = WANDREC_SOURCE_DIR "/config/cube-50mm.toml";
  // supersample 1: rendering runs in the emulated guest, keep it cheap
  const std::string render = std::string("'" WANDREC_HIL_WANDREC_CLI "' render --trajectory ") +
                             (work / "poses.csv").string() + " --cube '" + cube_file +
                             "' --camera " + (work / "camera.toml").string() + " --out " +
                             (work / "frames").string() + " --supersample 1 > " +
                             (work / "render.log").string() + " 2>&1";
  ASSERT_EQ(std::system(render.c_str()), 0)
      << "wandrec render failed: " << wandrec::hil::read_file((work / "render.log").string());
  std::vector<std::vector<std::uint8_t>> frames;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05zu.png", i);
    const cv::Mat m = cv::imread((work / "frames" / name).string(), cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(m.empty()) << "wandrec render wrote no " << name;
    ASSERT_EQ(m.cols, kWidth);
    ASSERT_EQ(m.rows, kHeight);
    ASSERT_TRUE(m.isContinuous());
    frames.emplace_back(m.data, m.data + m.total());
  }
  const tr::CubeModel cube = tr::load_cube_model(cube_file);
  const tr::CameraModel cam = tr::load_camera_model(work / "camera.toml");
  FrameCollector sink;
  const Run r = run(V4L2_PIX_FMT_GREY, wandrec::drivers::PixelFormat::Gray8, frames, 14, 4, sink);
  ASSERT_GT(r.frames.size(), kWarmup);
  tr::CubeTracker tracker(cube, cam, tr::DetectorSettings{});
  std::set<int> tracked;
  for (std::size_t i = kWarmup; i < r.frames.size(); ++i) {
    const auto& f = r.frames[i];
    const int k = which(f, frames);
    ASSERT_GE(k, 0) << "captured frame " << i << " is none of the rendered frames";
    tracker.reset();  // every view on its own: the poses jump between patterns
    const auto got = tracker.track(tr::GrayImage{f.luma.data(), f.width, f.height, f.width},
                                   static_cast<double>(f.timestamp_ns) * 1e-9);
    ASSERT_TRUE(got.has_value()) << "no pose in captured frame " << i << " (pattern " << k << ")";
    const auto& T = truth[static_cast<std::size_t>(k)];
    const double dp = (got->sample.p - T.translation()).norm();
    const double da =
        Eigen::AngleAxisd(Eigen::Quaterniond(T.linear()).conjugate() * got->sample.q).angle() *
        180.0 / M_PI;
    EXPECT_LT(dp, kMaxPositionMm) << "frame " << i << " pattern " << k;
    EXPECT_LT(da, kMaxAngleDeg) << "frame " << i << " pattern " << k;
    if (tracked.insert(k).second) {
      std::cout << "pattern " << k << ": " << got->tags_used << " tags, position error " << dp
                << " mm, angle error " << da << " deg, reprojection " << got->reprojection_error_px
                << " px\n";
    }
  }
  EXPECT_GE(tracked.size(), 2u) << "the capture did not follow the changing output";
}

}  // namespace
