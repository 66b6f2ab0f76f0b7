// SPDX-License-Identifier: MIT
// Cube tracking cost per frame: CubeTracker::track (detection + cube pose)
// against bare apriltag_detector_detect with the same detector settings on
// the same rendered frames, at 640x480 and 1280x720, 1 and 2 threads.
// Frames: the 50 mm cube at 0.5 m showing 2-3 faces, white noise sigma 2
// grey levels, blur 0.5 px (docs/tracking.md quotes the numbers).
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <benchmark/benchmark.h>

#include <map>
#include <vector>

#include "tracker/cube_tracker.hpp"
#include "tracker/renderer.hpp"

namespace {

using namespace wandrec::tracker;

CameraModel camera(int res) {
  CameraModel c;
  if (res == 0) return c;  // 640x480, f 600
  c.width = 1280;
  c.height = 720;
  c.fx = c.fy = 900.0;  // the 640x480 camera's vertical field of view, 16:9
  c.cx = 639.5;
  c.cy = 359.5;
  return c;
}

const std::vector<cv::Mat>& frames(int res) {
  static std::map<int, std::vector<cv::Mat>> cache;
  auto& v = cache[res];
  if (v.empty()) {
    const Renderer r(default_cube_model(), camera(res));
    for (int i = 0; i < 4; ++i) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = (Eigen::AngleAxisd(0.6 + 0.1 * i, Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(-0.4, Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
      T.translation() = Eigen::Vector3d(-40.0 + 25 * i, 10.0, 500.0);
      RenderOptions o;
      o.noise_sigma = 2.0;
      o.blur_sigma = 0.5;
      o.supersample = 2;
      o.seed = static_cast<std::uint64_t>(i + 1);
      v.push_back(r.render(T, o));
    }
  }
  return v;
}

GrayImage view(const cv::Mat& m) {
  return {m.data, m.cols, m.rows, static_cast<int>(m.step[0])};
}

void BM_CubeTracker(benchmark::State& state) {
  const int res = static_cast<int>(state.range(0));
  DetectorSettings s;
  s.threads = static_cast<int>(state.range(1));
  const auto& fs = frames(res);
  CubeTracker tr(default_cube_model(), camera(res), s);
  std::size_t i = 0;
  double t = 0.0;
  for (auto _ : state) {
    auto p = tr.track(view(fs[i++ % fs.size()]), t);
    t += 1.0 / 30.0;
    benchmark::DoNotOptimize(p);
  }
  state.counters["poses"] = static_cast<double>(tr.stats().poses);
}

void BM_BareDetector(benchmark::State& state) {
  const int res = static_cast<int>(state.range(0));
  const DetectorSettings s;  // the same settings CubeTracker uses
  const auto& fs = frames(res);
  apriltag_family_t* fam = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, fam, s.max_hamming);
  td->quad_decimate = static_cast<float>(s.decimate);
  td->quad_sigma = static_cast<float>(s.blur);
  td->nthreads = static_cast<int>(state.range(1));
  td->refine_edges = s.refine_edges;
  td->decode_sharpening = s.decode_sharpening;
  std::size_t i = 0;
  for (auto _ : state) {
    const cv::Mat& m = fs[i++ % fs.size()];
    image_u8_t im{m.cols, m.rows, static_cast<int>(m.step[0]), m.data};
    zarray_t* d = apriltag_detector_detect(td, &im);
    benchmark::DoNotOptimize(d);
    apriltag_detections_destroy(d);
  }
  apriltag_detector_destroy(td);
  tag36h11_destroy(fam);
}

// Args: resolution (0 = 640x480, 1 = 1280x720), detector threads.
BENCHMARK(BM_CubeTracker)
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_BareDetector)
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
