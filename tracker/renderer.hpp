// SPDX-License-Identifier: MIT
#pragma once
// Ground-truth renderer: draws the textured cube (the real tag bitmaps of its
// family, white faces, Lambert shading) or a flat AprilTag calibration grid
// at a known pose through the camera model (pinhole plus its distortion, by
// ray casting with supersampling), then optional blur, lighting change and
// sensor noise. Output is an 8-bit grey cv::Mat of the camera's size.
// Deterministic: the same inputs and seed give the same bytes.
// A Renderer is immutable after construction; render() is const and may be
// called from several threads at once.
#include <Eigen/Geometry>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "tracker/camera_model.hpp"
#include "tracker/cube_model.hpp"
#include "tracker/tag_family.hpp"

namespace wandrec::tracker {

struct RenderOptions {
  double noise_sigma = 0.0;     // Gaussian sensor noise, grey levels (standard deviation)
  double noise_grain_px = 0.0;  // spatial correlation of the noise (Gaussian sigma, pixels;
                                // 0 = white). Camera ISPs denoise, leaving grainy noise;
                                // noise_sigma stays the final standard deviation.
  double blur_sigma = 0.0;      // Gaussian optical blur, pixels
  double gain = 1.0;            // global lighting change (multiplies)
  double offset = 0.0;          // grey levels added
  Eigen::Vector3d light_dir{0.3, 0.5, 1.0};  // direction light travels, camera frame
  double ambient = 0.45;                     // share of light that ignores the direction
  double background = 0.35;                  // albedo of the backdrop (0..1)
  int supersample = 3;                       // rays per pixel per axis
  std::uint64_t seed = 1;                    // noise seed
  std::vector<cv::Rect> occluders;           // image rectangles painted over (after shading)
  double occluder_level = 60.0;              // their grey level
};

// A flat calibration target: rows x cols tags of one family, ids first_id
// row by row, black squares tag_size_mm wide, gap_mm apart. Target frame:
// origin at the grid centre, x along columns, y along rows, z into the board;
// the printed side faces -z.
struct GridTarget {
  std::string family = "tag36h11";
  int rows = 4;
  int cols = 5;
  double tag_size_mm = 30.0;
  double gap_mm = 10.0;
  int first_id = 0;

  double pitch_mm() const { return tag_size_mm + gap_mm; }
  // Centre of tag (row, col) in the target frame.
  Eigen::Vector3d tag_centre(int row, int col) const;
  // Detection corner k of tag `id` in the target frame, into `out`; false
  // when the tag is not on the target.
  bool corner(int id, int k, Eigen::Vector3d& out) const;
};

class Renderer {
 public:
  Renderer(CubeModel cube, CameraModel camera);

  // The cube at camera_from_cube (mm) in the camera frame.
  cv::Mat render(const Eigen::Isometry3d& camera_from_cube, const RenderOptions& opt) const;
  // The pose in the frame tracker outputs use (world when the camera has
  // world_from_camera) converted to camera_from_cube.
  Eigen::Isometry3d camera_from(const Eigen::Isometry3d& pose) const;

  const CameraModel& camera() const { return camera_; }

 private:
  CubeModel cube_;
  CameraModel camera_;
  std::vector<TagBitmap> bitmaps_;  // per cube_.faces entry
};

cv::Mat render_grid(const GridTarget& grid, const CameraModel& camera,
                    const Eigen::Isometry3d& camera_from_target, const RenderOptions& opt);

}  // namespace wandrec::tracker
