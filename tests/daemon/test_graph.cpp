// SPDX-License-Identifier: MIT
// The stage graph: stop order, the luma converter's zero-copy pass and its
// conversion, the latest-frame slot holding frames by their keepalive
// (latest wins live, every frame in order when lossless).
#include <gtest/gtest.h>
#include <time.h>

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "daemon/control_commands.hpp"
#include "daemon/graph/graph.hpp"
#include "daemon/graph/latest_frame_slot.hpp"
#include "daemon/graph/luma_converter.hpp"
#include "daemon/graph/tracker_sink.hpp"
#include "drivers/frame.hpp"

using namespace wandrec::daemon;
using wandrec::drivers::Frame;
using wandrec::drivers::PixelFormat;

namespace {
// A node that notes when it stops.
struct NoteNode final : Node {
  std::string label;
  std::vector<std::string>& log;
  NoteNode(std::string l, std::vector<std::string>& g) : label(std::move(l)), log(g) {}
  std::string_view name() const override { return label; }
  void stop() override { log.push_back(label); }
};

struct Stoppable {
  std::vector<std::string>& log;
  void stop() { log.push_back("owned"); }
};

// Frames as received, with the address of their first pixel; optionally
// blocks each push until released (a slow tracker).
struct Collect final : wandrec::drivers::FrameSink {
  std::mutex mu;
  std::condition_variable cv;
  std::vector<Frame> frames;
  std::vector<const std::uint8_t*> data;
  std::string ended;
  bool hold = false;
  int released = 0;
  void push_frame(const Frame& f) override {
    std::unique_lock lock(mu);
    frames.push_back(f);
    data.push_back(f.data.data());
    cv.notify_all();
    if (hold) cv.wait(lock, [&] { return released >= static_cast<int>(frames.size()); });
  }
  void end_of_stream(const std::string& r) override {
    std::lock_guard lock(mu);
    ended = r;
    cv.notify_all();
  }
  void release() {
    std::lock_guard lock(mu);
    ++released;
    cv.notify_all();
  }
  template <class P>
  bool wait_for(P pred) {
    std::unique_lock lock(mu);
    return cv.wait_for(lock, std::chrono::seconds(10), pred);
  }
};

// A Gray8 frame whose pixels are owned by its keepalive; pixel (x, y) = seq + x + y.
Frame gray_frame(std::uint64_t seq, int w = 8, int h = 4, int stride = 10) {
  auto px = std::make_shared<std::vector<std::uint8_t>>(static_cast<std::size_t>(stride) * h, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) (*px)[y * stride + x] = static_cast<std::uint8_t>(seq + x + y);
  }
  Frame f;
  f.width = w;
  f.height = h;
  f.stride = stride;
  f.format = PixelFormat::Gray8;
  f.data = *px;
  f.sequence = seq;
  f.timestamp_ns = static_cast<std::int64_t>(seq) * 1000;
  f.keepalive = px;
  return f;
}
}  // namespace

TEST(Graph, StopsLastAddedFirstOnceAndOwnsWhatItAdopts) {
  std::vector<std::string> log;
  {
    Graph g;
    g.adopt("owned", std::make_unique<Stoppable>(Stoppable{log}));
    g.emplace<NoteNode>("tracker", log);
    g.emplace<NoteNode>("camera", log);
    EXPECT_EQ(g.stop_order(), (std::vector<std::string>{"camera", "tracker", "owned"}));
    g.stop();
    g.stop();
    EXPECT_TRUE(g.stopped());
  }  // the destructor does not stop again
  EXPECT_EQ(log, (std::vector<std::string>{"camera", "tracker", "owned"}));
  log.clear();
  {
    Graph g;
    g.emplace<NoteNode>("a", log);
    g.emplace<NoteNode>("b", log);
  }
  EXPECT_EQ(log, (std::vector<std::string>{"b", "a"}));
}

TEST(LumaConverter, PassesGray8OnWithoutACopy) {
  Collect out;
  LumaConverter conv(out);
  const Frame f = gray_frame(3);
  conv.push_frame(f);
  ASSERT_EQ(out.frames.size(), 1u);
  EXPECT_EQ(out.data[0], f.data.data());
  EXPECT_EQ(out.frames[0].keepalive.get(), f.keepalive.get());
  EXPECT_EQ(out.frames[0].stride, 10);
  EXPECT_EQ(conv.stats().frames, 1u);
  EXPECT_EQ(conv.stats().bad_frames, 0u);
}

TEST(LumaConverter, ConvertsYuyvIntoAFrameThatOwnsItsPixels) {
  Collect out;
  LumaConverter conv(out);
  // 4x2 YUYV, luma 10 * (index in row) + 100 * row, chroma 0x80.
  std::vector<std::uint8_t> yuyv;
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      yuyv.push_back(static_cast<std::uint8_t>(10 * x + 100 * y));
      yuyv.push_back(0x80);
    }
  }
  Frame f;
  f.width = 4;
  f.height = 2;
  f.stride = 8;
  f.format = PixelFormat::Yuyv;
  f.data = yuyv;
  conv.push_frame(f);
  yuyv.assign(yuyv.size(), 0xFF);  // the source reuses its buffer
  ASSERT_EQ(out.frames.size(), 1u);
  const Frame& g = out.frames[0];
  EXPECT_EQ(g.format, PixelFormat::Gray8);
  ASSERT_TRUE(g.keepalive);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) EXPECT_EQ(g.data[y * g.stride + x], 10 * x + 100 * y);
  }
}

TEST(LumaConverter, CountsAndDropsFramesThatDoNotFitTheirData) {
  Collect out;
  LumaConverter conv(out);
  Frame bad = gray_frame(1);
  bad.height = 40;  // 400 bytes needed, 40 held
  conv.push_frame(bad);
  Frame zero = gray_frame(2);
  zero.width = 0;
  conv.push_frame(zero);
  EXPECT_TRUE(out.frames.empty());
  EXPECT_EQ(conv.stats().frames, 2u);
  EXPECT_EQ(conv.stats().bad_frames, 2u);
  EXPECT_NE(conv.stats().last_error.find("0x4 stride 10"), std::string::npos)
      << conv.stats().last_error;
}

TEST(LatestFrameSlot, LiveKeepsTheNewestFrameByItsKeepaliveAndCountsTheRest) {
  Collect out;
  out.hold = true;  // the tracker is busy with the first frame
  LatestFrameSlot slot(out, false);
  std::vector<Frame> sent;
  for (std::uint64_t i = 1; i <= 5; ++i) sent.push_back(gray_frame(i));
  slot.push_frame(sent[0]);
  ASSERT_TRUE(out.wait_for([&] { return out.frames.size() == 1; }));
  for (int i = 1; i < 5; ++i) slot.push_frame(sent[i]);  // 2, 3, 4 overwritten by 5
  const std::weak_ptr<const void> overwritten = sent[1].keepalive;
  sent[1] = {};
  EXPECT_TRUE(overwritten.expired());  // the slot let go of an overwritten frame
  out.release();
  ASSERT_TRUE(out.wait_for([&] { return out.frames.size() == 2; }));
  out.release();
  slot.stop();
  EXPECT_EQ(out.frames[1].sequence, 5u);
  EXPECT_EQ(out.data[1], sent[4].data.data());  // the capture buffer itself
  EXPECT_EQ(out.frames[1].data[0], 5);
  EXPECT_EQ(slot.skipped(), 3u);
}

TEST(LatestFrameSlot, LosslessDeliversEveryFrameInOrderThenTheEnd) {
  Collect out;
  LatestFrameSlot slot(out, true);
  std::thread capture([&] {
    for (std::uint64_t i = 1; i <= 200; ++i) slot.push_frame(gray_frame(i));
    slot.end_of_stream("replay file ended");
  });
  capture.join();
  ASSERT_TRUE(out.wait_for([&] { return !out.ended.empty(); }));
  slot.stop();
  ASSERT_EQ(out.frames.size(), 200u);
  for (std::uint64_t i = 0; i < 200; ++i) EXPECT_EQ(out.frames[i].sequence, i + 1);
  EXPECT_EQ(out.ended, "replay file ended");
  EXPECT_EQ(slot.skipped(), 0u);
}

TEST(LatestFrameSlot, CopiesAFrameThatOnlyLendsItsPixels) {
  Collect out;
  LatestFrameSlot slot(out, true);
  std::vector<std::uint8_t> px(40, 7);
  Frame f = gray_frame(1);
  f.data = px;
  f.keepalive.reset();
  slot.push_frame(f);  // lossless: returns once the frame went through
  px.assign(40, 0);
  slot.stop();
  ASSERT_EQ(out.frames.size(), 1u);
  EXPECT_NE(out.data[0], px.data());
  EXPECT_EQ(out.frames[0].data[0], 7);
  EXPECT_TRUE(out.frames[0].keepalive);
}

TEST(LatestFrameSlot, StopReleasesACaptureThreadWaitingLossless) {
  Collect out;
  out.hold = true;  // the tracker never finishes
  LatestFrameSlot slot(out, true);
  std::atomic<int> returned{0};
  std::thread capture([&] {
    slot.push_frame(gray_frame(1));
    ++returned;
  });
  ASSERT_TRUE(out.wait_for([&] { return out.frames.size() == 1; }));
  std::thread stopper([&] { slot.stop(); });
  // The capture thread returns while the tracker still holds its frame.
  for (int i = 0; i < 1000 && returned == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(returned, 1);
  out.release();  // let the detection thread leave its push so stop() can join it
  capture.join();
  stopper.join();
}

namespace {
// Poses as the tracker passes them on.
struct PoseCount final : PoseSink {
  std::atomic<int> poses{0};
  std::atomic<bool> ended{false};
  void push_pose(std::int64_t, const wandrec::tracker::TrackedPose&) override { ++poses; }
  void end_of_poses(const std::string&) override { ended = true; }
};

std::unique_ptr<wandrec::tracker::CubeTracker> blank_tracker() {
  return std::make_unique<wandrec::tracker::CubeTracker>(wandrec::tracker::default_cube_model(),
                                                         wandrec::tracker::CameraModel{},
                                                         wandrec::tracker::DetectorSettings{});
}

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// A blank 640x480 frame (no cube) of the camera's sequence `seq` at `ts_ns`.
Frame blank_frame(std::uint64_t seq, std::int64_t ts_ns) {
  auto px = std::make_shared<std::vector<std::uint8_t>>(640u * 480u, 128);
  Frame f;
  f.width = 640;
  f.height = 480;
  f.stride = 640;
  f.data = *px;
  f.sequence = seq;
  f.timestamp_ns = ts_ns;
  f.keepalive = px;
  return f;
}

// A camera whose driver reports lost frames.
struct LossySource final : wandrec::drivers::FrameSource {
  void start(wandrec::drivers::FrameSink&) override {}
  void stop() override {}
  wandrec::drivers::SourceStats stats() const override { return {0, 7, 0}; }
  std::string describe() const override { return "lossy"; }
};
}  // namespace

// Late: tracking finished after the next frame was due (capture time plus
// the frame period). Frames captured 10 s ago at 30 fps are all late but
// the first (no period known yet); frames due 100 s from now never are; a
// gap in the sequence (a skipped frame) does not stretch the period.
TEST(TrackerSink, CountsFramesFinishedAfterTheNextWasDue) {
  constexpr std::int64_t kPeriod = 33'333'333;
  PoseCount poses;
  TrackerSink past(blank_tracker(), poses);
  const std::int64_t t0 = monotonic_ns() - 10'000'000'000;
  for (std::uint64_t s : {1u, 2u, 3u, 5u, 6u}) {
    past.push_frame(blank_frame(s, t0 + static_cast<std::int64_t>(s) * kPeriod));
  }
  EXPECT_EQ(past.stats().frames, 5u);
  EXPECT_EQ(past.stats().late, 4u);
  EXPECT_EQ(past.stats().tracked, 0u);  // no cube in a blank frame

  TrackerSink future(blank_tracker(), poses);
  const std::int64_t t1 = monotonic_ns() + 100'000'000'000;
  for (std::uint64_t s = 1; s <= 5; ++s) {
    future.push_frame(blank_frame(s, t1 + static_cast<std::int64_t>(s) * kPeriod));
  }
  EXPECT_EQ(future.stats().frames, 5u);
  EXPECT_EQ(future.stats().late, 0u);

  // The period is the time between two tracked frames over the sequence
  // numbers between them: 0.9 s over 100 numbers is 9 ms, so a frame
  // captured 100 ms ago is late (over 0.9 s it would not be).
  TrackerSink gap(blank_tracker(), poses);
  const std::int64_t now = monotonic_ns();
  gap.push_frame(blank_frame(1, now - 1'000'000'000));
  gap.push_frame(blank_frame(101, now - 100'000'000));
  EXPECT_EQ(gap.stats().late, 1u);
}

// Dropped: the one-frame slot before a busy tracker overwrites frames (a
// camera faster than tracking), and the driver's own losses add to them.
// Every frame that came in is either tracked or dropped.
TEST(TrackerSink, FramesOverwrittenBeforeTrackingAreDropped) {
  PoseCount poses;
  TrackerSink tracker(blank_tracker(), poses);
  LatestFrameSlot slot(tracker, false);
  LumaConverter conv(slot);
  LossySource source;
  const std::int64_t t0 = monotonic_ns();
  constexpr std::uint64_t kFrames = 40;
  for (std::uint64_t s = 1; s <= kFrames; ++s) {
    conv.push_frame(blank_frame(s, t0 + static_cast<std::int64_t>(s) * 1'000'000));  // 1 kHz
  }
  slot.end_of_stream("end");  // passed on after the frame in the slot
  for (int i = 0; i < 1000 && !poses.ended; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(poses.ended);
  slot.stop();
  const FrameCounts c = frame_counts(conv, slot, tracker, &source);
  EXPECT_EQ(c.frames, kFrames);
  EXPECT_EQ(tracker.stats().frames + slot.skipped(), kFrames);
  EXPECT_GE(slot.skipped(), 1u);  // pushes take microseconds, a detection milliseconds
  EXPECT_EQ(c.dropped, slot.skipped() + 7);
  EXPECT_EQ(c.tracked, 0u);
}
