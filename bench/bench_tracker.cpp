// SPDX-License-Identifier: MIT
// Cube tracking cost per frame: CubeTracker::track (detection + cube pose)
// against bare apriltag_detector_detect with the same detector settings on
// the same rendered frames, at 640x480 and 1280x720, 1 and 2 threads.
// Frames: the 50 mm cube at 0.5 m showing 2-3 faces, white noise sigma 2
// grey levels, blur 0.5 px (docs/tracking.md quotes the numbers).
//
// BM_Accuracy (run alone with --benchmark_filter=Accuracy) measures pose
// accuracy against the renderer's truth on a tumbling take (the cube
// 0.41-0.55 m away, 1-3 faces, noise sigma 2, blur 0.5 px), for
// CubeTracker and for a straightforward baseline: AprilTag detection with
// the same settings, then one solvePnP over the corners of every detected
// tag of the cube. The counters are the table of docs/tracking.md.
//
// BM_RegionCost (--benchmark_filter=RegionCost) tracks the same tumbling
// take with the region search (DetectorSettings::roi, the default) and
// with every whole frame searched, and runs bare apriltag_detector_detect
// on every frame, all in one run: CPU time per frame of each (this
// thread's clock, so other load on the machine does not count), the ratios
// and the accuracy of both trackers against the truth.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <benchmark/benchmark.h>
#include <time.h>

#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <vector>

#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/cube_tracker.hpp"
#include "tracker/pose_convert.hpp"
#include "tracker/renderer.hpp"

namespace {

using namespace wandrec::tracker;

CameraModel camera(int res) {
  return res == 0 ? CameraModel{} : testing::hd_camera();  // 640x480 f 600, or 1280x720 f 900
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
  s.roi = false;  // every whole frame: the cost of the tracker over the detector's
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

// The tumbling take at one resolution and its truth (camera_from_cube).
struct Take {
  std::vector<cv::Mat> frames;
  std::vector<Eigen::Isometry3d> truth;
};

constexpr int kTakeFrames = 150;

const Take& take(int res) {
  static std::map<int, Take> cache;
  Take& tk = cache[res];
  if (tk.frames.empty()) {
    const Renderer r(default_cube_model(), camera(res));
    for (int i = 0; i < kTakeFrames; ++i) {
      const Eigen::Isometry3d T = wandrec::tracker::testing::tumbling(i, kTakeFrames);
      RenderOptions o;
      o.noise_sigma = 2.0;
      o.blur_sigma = 0.5;
      o.seed = static_cast<std::uint64_t>(1000 + i);
      tk.frames.push_back(r.render(T, o));
      tk.truth.push_back(T);
    }
  }
  return tk;
}

// The straightforward tracker: every detected tag of the cube, one
// iterative solvePnP over all their corners (no seeds, no weights).
class Baseline {
 public:
  explicit Baseline(const CameraModel& cam) : cam_(cam), detector_(cube_.family, {}) {
    K_ = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  }
  std::optional<Eigen::Isometry3d> track(const cv::Mat& m) {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    for (const TagObservation& o : detector_.detect(view(m))) {
      const CubeFace* f = cube_.face(o.id);
      if (f == nullptr) continue;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector3d c = cube_.corner_in_cube(*f, k);
        object.emplace_back(c.x(), c.y(), c.z());
        const auto& px = o.corners[static_cast<std::size_t>(k)];
        image.emplace_back(px[0], px[1]);
      }
    }
    if (object.empty()) return std::nullopt;
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(object, image, K_, cv::noArray(), rvec, tvec)) return std::nullopt;
    return to_isometry(rvec, tvec);
  }

 private:
  CubeModel cube_ = default_cube_model();
  CameraModel cam_;
  TagDetector detector_;
  cv::Mat K_;
};

// Args: resolution (0 = 640x480, 1 = 1280x720), tracker (0 = baseline,
// 1 = CubeTracker, 2 = CubeTracker with refine_corners off). One
// iteration runs the whole take.
void BM_Accuracy(benchmark::State& state) {
  const int res = static_cast<int>(state.range(0));
  const bool ours = state.range(1) >= 1;
  DetectorSettings settings;
  settings.refine_corners = state.range(1) != 2;
  const Take& tk = take(res);
  double sq = 0.0, worst = 0.0, asq = 0.0, aworst = 0.0, tags = 0.0;
  int posed = 0;
  for (auto _ : state) {
    sq = worst = asq = aworst = tags = 0.0;
    posed = 0;
    CubeTracker tr(default_cube_model(), camera(res), settings);
    Baseline base(camera(res));
    for (std::size_t i = 0; i < tk.frames.size(); ++i) {
      std::optional<Eigen::Isometry3d> T;
      if (ours) {
        if (auto p = tr.track(view(tk.frames[i]), static_cast<double>(i) / 30.0)) {
          T = wandrec::tracker::testing::pose(p->sample.p, p->sample.q);
          tags += p->tags_used;
        }
      } else {
        T = base.track(tk.frames[i]);
      }
      if (!T) continue;
      ++posed;
      const double e = (T->translation() - tk.truth[i].translation()).norm();
      const double a =
          Eigen::AngleAxisd(T->linear().transpose() * tk.truth[i].linear()).angle() * 180.0 / M_PI;
      sq += e * e;
      asq += a * a;
      worst = std::max(worst, e);
      aworst = std::max(aworst, a);
    }
  }
  state.counters["frames"] = static_cast<double>(tk.frames.size());
  state.counters["posed"] = posed;
  state.counters["pos_rms_mm"] = std::sqrt(sq / posed);
  state.counters["pos_max_mm"] = worst;
  state.counters["rot_rms_deg"] = std::sqrt(asq / posed);
  state.counters["rot_max_deg"] = aworst;
  if (ours) state.counters["tags_per_pose"] = tags / posed;
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct TakeRun {
  double cpu_s = 0.0;
  double pos_rms = 0.0, rot_rms = 0.0;
  int posed = 0;
  TrackerStats stats;
};

TakeRun track_take(const Take& tk, int res, bool roi) {
  DetectorSettings s;
  s.roi = roi;
  CubeTracker tr(default_cube_model(), camera(res), s);
  TakeRun r;
  double sq = 0.0, asq = 0.0;
  for (std::size_t i = 0; i < tk.frames.size(); ++i) {
    const double t0 = thread_cpu_seconds();
    auto p = tr.track(view(tk.frames[i]), static_cast<double>(i) / 30.0);
    r.cpu_s += thread_cpu_seconds() - t0;
    if (!p) continue;
    ++r.posed;
    const Eigen::Isometry3d T = wandrec::tracker::testing::pose(p->sample.p, p->sample.q);
    const double e = (T.translation() - tk.truth[i].translation()).norm();
    const double a =
        Eigen::AngleAxisd(T.linear().transpose() * tk.truth[i].linear()).angle() * 180.0 / M_PI;
    sq += e * e;
    asq += a * a;
  }
  r.pos_rms = std::sqrt(sq / std::max(r.posed, 1));
  r.rot_rms = std::sqrt(asq / std::max(r.posed, 1));
  r.stats = tr.stats();
  return r;
}

double bare_detect_take(const Take& tk) {
  const DetectorSettings s;
  apriltag_family_t* fam = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, fam, s.max_hamming);
  td->quad_decimate = static_cast<float>(s.decimate);
  td->quad_sigma = static_cast<float>(s.blur);
  td->nthreads = 1;
  td->refine_edges = s.refine_edges;
  td->decode_sharpening = s.decode_sharpening;
  double cpu = 0.0;
  for (const cv::Mat& m : tk.frames) {
    image_u8_t im{m.cols, m.rows, static_cast<int>(m.step[0]), m.data};
    const double t0 = thread_cpu_seconds();
    zarray_t* d = apriltag_detector_detect(td, &im);
    cpu += thread_cpu_seconds() - t0;
    apriltag_detections_destroy(d);
  }
  apriltag_detector_destroy(td);
  tag36h11_destroy(fam);
  return cpu;
}

// Arg: resolution (0 = 640x480, 1 = 1280x720). One iteration tracks the
// take three ways; the counters are from the last iteration.
void BM_RegionCost(benchmark::State& state) {
  const int res = static_cast<int>(state.range(0));
  const Take& tk = take(res);
  const double n = static_cast<double>(tk.frames.size());
  TakeRun roi, full;
  double bare = 0.0;
  for (auto _ : state) {
    roi = track_take(tk, res, true);
    full = track_take(tk, res, false);
    bare = bare_detect_take(tk);
  }
  state.counters["roi_ms"] = 1e3 * roi.cpu_s / n;
  state.counters["full_ms"] = 1e3 * full.cpu_s / n;
  state.counters["bare_detect_ms"] = 1e3 * bare / n;
  state.counters["roi_over_full"] = roi.cpu_s / full.cpu_s;
  state.counters["roi_over_bare"] = roi.cpu_s / bare;
  state.counters["roi_detect_ms"] = 1e3 * roi.stats.detect_seconds / n;
  state.counters["roi_frames"] = static_cast<double>(roi.stats.roi_frames);
  state.counters["roi_fallbacks"] = static_cast<double>(roi.stats.roi_fallbacks);
  state.counters["posed_roi"] = roi.posed;
  state.counters["posed_full"] = full.posed;
  state.counters["pos_rms_roi"] = roi.pos_rms;
  state.counters["pos_rms_full"] = full.pos_rms;
  state.counters["rot_rms_roi"] = roi.rot_rms;
  state.counters["rot_rms_full"] = full.rot_rms;
}

BENCHMARK(BM_RegionCost)->Arg(0)->Arg(1)->Iterations(3)->Unit(benchmark::kMillisecond);

BENCHMARK(BM_Accuracy)
    ->ArgsProduct({{0, 1}, {0, 1, 2}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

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
