// SPDX-License-Identifier: MIT
// The daemon's capture chain in real time: a rendered moving take (the
// tumbling take of bench_tracker: the 50 mm cube 0.41-0.55 m away, 1-3
// faces, noise sigma 2, blur 0.5 px) is handed, each frame at its due time
// as a camera would, to the daemon's LatestFrameSlot (one frame; a frame
// arriving while the tracker is busy overwrites the waiting one) and
// TrackerSink (CubeTracker with default settings: the region search on).
// Counters per take: frames, tracked, late (tracking finished after the
// next frame was due) and dropped (overwritten in the slot), and the CPU
// time of the process per frame and as a share of the frame period. Run it on one
// core, `taskset -c 1 bench_realtime`, so that the camera thread and the
// tracker share it as on a loaded board (docs/tracking.md, Budget).
// Args: resolution (0 = 640x480, 1 = 1280x720), frames per second.
#include <benchmark/benchmark.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <thread>
#include <vector>

#include "daemon/graph/latest_frame_slot.hpp"
#include "daemon/graph/tracker_sink.hpp"
#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/cube_tracker.hpp"
#include "tracker/renderer.hpp"

namespace {

using namespace wandrec::tracker;
using wandrec::daemon::LatestFrameSlot;
using wandrec::daemon::TrackerSink;

CameraModel camera(int res) {
  return res == 0 ? CameraModel{} : testing::hd_camera();  // 640x480 f 600, or 1280x720 f 900
}

constexpr int kFrames = 150;

const std::vector<cv::Mat>& take(int res) {
  static std::map<int, std::vector<cv::Mat>> cache;
  auto& v = cache[res];
  if (v.empty()) {
    const Renderer r(default_cube_model(), camera(res));
    for (int i = 0; i < kFrames; ++i) {
      RenderOptions o;
      o.noise_sigma = 2.0;
      o.blur_sigma = 0.5;
      o.supersample = 2;
      o.seed = static_cast<std::uint64_t>(1000 + i);
      v.push_back(r.render(testing::tumbling(i, kFrames), o));
    }
  }
  return v;
}

struct Poses final : wandrec::daemon::PoseSink {
  std::atomic<bool> ended{false};
  void push_pose(std::int64_t, const TrackedPose&) override {}
  void end_of_poses(const std::string&) override { ended = true; }
};

std::int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void BM_RealTimeReplay(benchmark::State& state) {
  const int res = static_cast<int>(state.range(0));
  const std::int64_t period = 1'000'000'000 / state.range(1);
  const auto& frames = take(res);
  wandrec::daemon::TrackerStats ts;
  std::uint64_t dropped = 0;
  double cpu_s = 0.0;
  for (auto _ : state) {
    timespec c0{}, c1{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
    Poses poses;
    TrackerSink tracker(
        std::make_unique<CubeTracker>(default_cube_model(), camera(res), DetectorSettings{}),
        poses);
    LatestFrameSlot slot(tracker, false);
    const std::int64_t t0 = monotonic_ns() + 20'000'000;
    for (int i = 0; i < kFrames; ++i) {
      const std::int64_t due = t0 + i * period;
      timespec at{static_cast<time_t>(due / 1'000'000'000), static_cast<long>(due % 1'000'000'000)};
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, nullptr);
      const cv::Mat& m = frames[static_cast<std::size_t>(i)];
      wandrec::drivers::Frame f;
      f.width = m.cols;
      f.height = m.rows;
      f.stride = static_cast<int>(m.step[0]);
      f.data = {m.data, m.step[0] * static_cast<std::size_t>(m.rows)};
      f.timestamp_ns = due;
      f.sequence = static_cast<std::uint64_t>(i + 1);
      f.keepalive = std::shared_ptr<const void>(m.data, [](const void*) {});  // the take owns it
      slot.push_frame(f);
    }
    slot.end_of_stream("take ended");
    while (!poses.ended) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    slot.stop();
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
    cpu_s = static_cast<double>(c1.tv_sec - c0.tv_sec) +
            1e-9 * static_cast<double>(c1.tv_nsec - c0.tv_nsec);
    ts = tracker.stats();
    dropped = slot.skipped();
  }
  state.counters["frames"] = kFrames;
  state.counters["tracked"] = static_cast<double>(ts.tracked);
  state.counters["late"] = static_cast<double>(ts.late);
  state.counters["dropped"] = static_cast<double>(dropped);
  // CPU time of the whole chain (camera thread and tracker) per frame, and
  // as a share of the frame period: what the take costs whatever else runs.
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu_s / kFrames;
  state.counters["cpu_share_of_period"] = cpu_s / kFrames / (1e-9 * static_cast<double>(period));
}

BENCHMARK(BM_RealTimeReplay)
    ->Args({0, 60})
    ->Args({1, 30})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
