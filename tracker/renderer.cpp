// SPDX-License-Identifier: MIT
// Compiled with -O2 even in Debug builds (tracker/CMakeLists.txt): tests
// render hundreds of thousands of rays per frame.
#include "tracker/renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

namespace wandrec::tracker {
namespace {

constexpr float kWhite = 0.9f;   // albedo of white paper
constexpr float kBlack = 0.06f;  // albedo of black ink

float cell_albedo(unsigned char v) {
  return v >= 128 ? kWhite : kBlack;
}

// Normalised image coordinates (x/z, y/z) of the ray through pixel (u, v):
// inverts the distortion by fixed-point iteration (as cv::undistortPoints).
inline void pixel_ray(const CameraModel& c, double u, double v, double& x, double& y) {
  const double xd = (u - c.cx) / c.fx;
  const double yd = (v - c.cy) / c.fy;
  x = xd;
  y = yd;
  if (!c.has_distortion()) return;
  const double k1 = c.dist[0], k2 = c.dist[1], p1 = c.dist[2], p2 = c.dist[3], k3 = c.dist[4];
  for (int it = 0; it < 20; ++it) {
    const double r2 = x * x + y * y;
    const double icdist = 1.0 / (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)));
    const double dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    const double dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
    x = (xd - dx) * icdist;
    y = (yd - dy) * icdist;
  }
}

// Casts supersampled rays through every pixel; `shade(o, d)` returns the
// shaded albedo for a ray (origin o, direction d, camera frame) or a
// negative value for a miss. Then backdrop, blur, lighting, occluders, noise.
template <class Shade>
cv::Mat cast(const CameraModel& cam, const RenderOptions& opt, Shade shade) {
  if (opt.supersample < 1 || opt.supersample > 8) {
    throw std::invalid_argument("render: supersample must be 1..8");
  }
  cv::Mat f(cam.height, cam.width, CV_32F);
  const int s = opt.supersample;
  const double inv = 1.0 / (s * s);
  for (int r = 0; r < cam.height; ++r) {
    float* row = f.ptr<float>(r);
    for (int c = 0; c < cam.width; ++c) {
      double acc = 0.0;
      for (int j = 0; j < s; ++j) {
        for (int i = 0; i < s; ++i) {
          const double u = c + (i + 0.5) / s - 0.5;
          const double v = r + (j + 0.5) / s - 0.5;
          double x = 0.0, y = 0.0;
          pixel_ray(cam, u, v, x, y);
          const double a = shade(x, y);
          acc += a >= 0.0 ? a : opt.background * (0.9 + 0.2 * v / cam.height);
        }
      }
      row[c] = static_cast<float>(acc * inv * 255.0);
    }
  }
  if (opt.blur_sigma > 0.0) cv::GaussianBlur(f, f, cv::Size(0, 0), opt.blur_sigma);
  f = f * opt.gain + opt.offset;
  for (const cv::Rect& rc : opt.occluders) {
    const cv::Rect clipped = rc & cv::Rect(0, 0, cam.width, cam.height);
    f(clipped).setTo(opt.occluder_level);
  }
  if (opt.noise_sigma > 0.0) {
    std::mt19937_64 rng(opt.seed);
    std::normal_distribution<float> unit(0.0f, 1.0f);
    cv::Mat n(cam.height, cam.width, CV_32F);
    for (int r = 0; r < cam.height; ++r) {
      float* row = n.ptr<float>(r);
      for (int c = 0; c < cam.width; ++c) row[c] = unit(rng);
    }
    double scale = opt.noise_sigma;
    if (opt.noise_grain_px > 0.0) {
      // Correlate, then restore the requested standard deviation: the blur
      // scales white noise by the root of the kernel's sum of squares.
      const int k = 2 * static_cast<int>(std::ceil(4.0 * opt.noise_grain_px)) + 1;
      const cv::Mat g = cv::getGaussianKernel(k, opt.noise_grain_px, CV_64F);
      const double ss = g.dot(g);
      cv::GaussianBlur(n, n, cv::Size(k, k), opt.noise_grain_px, opt.noise_grain_px,
                       cv::BORDER_REFLECT_101);
      scale /= ss;  // 2-D kernel = outer product: sum of squares ss^2, root ss
    }
    f += n * scale;
  }
  cv::Mat out;
  f.convertTo(out, CV_8U);  // rounds and saturates
  return out;
}

double lambert(const RenderOptions& opt, const Eigen::Vector3d& normal_camera) {
  const Eigen::Vector3d l = opt.light_dir.normalized();
  const double d = std::max(0.0, -normal_camera.dot(l));
  return opt.ambient + (1.0 - opt.ambient) * d;
}

}  // namespace

Eigen::Vector3d GridTarget::tag_centre(int row, int col) const {
  return {(col - (cols - 1) / 2.0) * pitch_mm(), (row - (rows - 1) / 2.0) * pitch_mm(), 0.0};
}

bool GridTarget::corner(int id, int k, Eigen::Vector3d& out) const {
  const int i = id - first_id;
  if (i < 0 || i >= rows * cols) return false;
  static constexpr std::array<std::array<double, 2>, 4> sign{{{-1, 1}, {1, 1}, {1, -1}, {-1, -1}}};
  const auto& sg = sign[static_cast<std::size_t>(k & 3)];
  out = tag_centre(i / cols, i % cols) +
        Eigen::Vector3d(sg[0] * tag_size_mm / 2.0, sg[1] * tag_size_mm / 2.0, 0.0);
  return true;
}

Renderer::Renderer(CubeModel cube, CameraModel camera)
    : cube_(std::move(cube)), camera_(std::move(camera)) {
  TagFamilyPtr fam = make_tag_family(cube_.family);
  for (const CubeFace& f : cube_.faces) bitmaps_.push_back(tag_bitmap(*fam, f.id));
}

Eigen::Isometry3d Renderer::camera_from(const Eigen::Isometry3d& pose) const {
  if (camera_.world_from_camera) return camera_.world_from_camera->inverse() * pose;
  return pose;
}

cv::Mat Renderer::render(const Eigen::Isometry3d& camera_from_cube,
                         const RenderOptions& opt) const {
  // Everything in the cube frame: ray origin and the per-face lookups.
  const Eigen::Isometry3d cube_from_camera = camera_from_cube.inverse();
  const Eigen::Matrix3d R = cube_from_camera.linear();
  const Eigen::Vector3d o = cube_from_camera.translation();
  const double h = cube_.edge_mm / 2.0;
  struct FaceLookup {
    const TagBitmap* bitmap = nullptr;
    Eigen::Isometry3d tag_from_cube;
    double cell = 1.0;
    double shade = 1.0;
  };
  std::array<FaceLookup, 6> faces{};  // index: axis * 2 + (negative ? 1 : 0)
  for (int a = 0; a < 3; ++a) {
    for (int neg = 0; neg < 2; ++neg) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[a] = neg ? -1.0 : 1.0;
      faces[static_cast<std::size_t>(a * 2 + neg)].shade =
          lambert(opt, camera_from_cube.linear() * n);
    }
  }
  for (std::size_t i = 0; i < cube_.faces.size(); ++i) {
    const CubeFace& f = cube_.faces[i];
    int a = 0;
    f.normal.cwiseAbs().maxCoeff(&a);
    FaceLookup& fl = faces[static_cast<std::size_t>(a * 2 + (f.normal[a] < 0 ? 1 : 0))];
    fl.bitmap = &bitmaps_[i];
    fl.tag_from_cube = f.cube_from_tag.inverse();
    fl.cell = cube_.tag_size_mm / bitmaps_[i].black_cells;
  }
  auto shade = [&](double x, double y) -> double {
    const Eigen::Vector3d d = R * Eigen::Vector3d(x, y, 1.0);
    double tnear = -1e300, tfar = 1e300;
    int axis = -1;
    bool negative = false;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(d[a]) < 1e-15) {
        if (o[a] < -h || o[a] > h) return -1.0;
        continue;
      }
      double t0 = (-h - o[a]) / d[a];
      double t1 = (h - o[a]) / d[a];
      bool neg = true;  // entering through the -a face
      if (t0 > t1) {
        std::swap(t0, t1);
        neg = false;
      }
      if (t0 > tnear) {
        tnear = t0;
        axis = a;
        negative = neg;
      }
      tfar = std::min(tfar, t1);
    }
    if (axis < 0 || tnear > tfar || tnear <= 0.0) return -1.0;
    const FaceLookup& fl = faces[static_cast<std::size_t>(axis * 2 + (negative ? 1 : 0))];
    float albedo = kWhite;
    if (fl.bitmap != nullptr) {
      const Eigen::Vector3d p = fl.tag_from_cube * (o + tnear * d);
      const int n = fl.bitmap->size;
      const int col = static_cast<int>(std::floor(p.x() / fl.cell + n / 2.0));
      const int row = static_cast<int>(std::floor(p.y() / fl.cell + n / 2.0));
      if (col >= 0 && col < n && row >= 0 && row < n) albedo = cell_albedo(fl.bitmap->at(col, row));
    }
    return albedo * fl.shade;
  };
  return cast(camera_, opt, shade);
}

cv::Mat render_grid(const GridTarget& grid, const CameraModel& camera,
                    const Eigen::Isometry3d& camera_from_target, const RenderOptions& opt) {
  TagFamilyPtr fam = make_tag_family(grid.family);
  std::vector<TagBitmap> bitmaps;
  for (int i = 0; i < grid.rows * grid.cols; ++i)
    bitmaps.push_back(tag_bitmap(*fam, grid.first_id + i));
  const Eigen::Isometry3d target_from_camera = camera_from_target.inverse();
  const Eigen::Matrix3d R = target_from_camera.linear();
  const Eigen::Vector3d o = target_from_camera.translation();
  const double cell = grid.tag_size_mm / fam->width_at_border;
  const int n = fam->total_width;
  const double margin = grid.pitch_mm();
  const double half_w = grid.cols * grid.pitch_mm() / 2.0 + margin / 2.0;
  const double half_h = grid.rows * grid.pitch_mm() / 2.0 + margin / 2.0;
  const double board_shade = lambert(opt, camera_from_target.linear() * -Eigen::Vector3d::UnitZ());
  auto shade = [&](double x, double y) -> double {
    const Eigen::Vector3d d = R * Eigen::Vector3d(x, y, 1.0);
    if (std::abs(d.z()) < 1e-15) return -1.0;
    const double t = -o.z() / d.z();
    if (t <= 0.0) return -1.0;
    const Eigen::Vector3d p = o + t * d;
    if (std::abs(p.x()) > half_w || std::abs(p.y()) > half_h) return -1.0;
    const double fc = p.x() / grid.pitch_mm() + (grid.cols - 1) / 2.0;
    const double fr = p.y() / grid.pitch_mm() + (grid.rows - 1) / 2.0;
    const int tc = static_cast<int>(std::lround(fc));
    const int tr = static_cast<int>(std::lround(fr));
    float albedo = kWhite;
    if (tc >= 0 && tc < grid.cols && tr >= 0 && tr < grid.rows) {
      const Eigen::Vector3d q = p - grid.tag_centre(tr, tc);
      const int col = static_cast<int>(std::floor(q.x() / cell + n / 2.0));
      const int row = static_cast<int>(std::floor(q.y() / cell + n / 2.0));
      if (col >= 0 && col < n && row >= 0 && row < n) {
        albedo = cell_albedo(bitmaps[static_cast<std::size_t>(tr * grid.cols + tc)].at(col, row));
      }
    }
    return albedo * board_shade;
  };
  return cast(camera, opt, shade);
}

}  // namespace wandrec::tracker
