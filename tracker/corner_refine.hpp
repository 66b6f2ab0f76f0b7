// SPDX-License-Identifier: MIT
#pragma once
// Sub-pixel tag corners from the full-resolution image, whatever resolution
// the detector searched at: each of the four edges of the black square is
// located at about one point per pixel of its length (the dark-to-bright
// step across the boundary between the black square and the white border,
// found by integrating the profile between the two grey levels, which is
// unbiased for any symmetric blur), a straight line is fitted to those
// points (outliers dropped), and each corner is the intersection of its two
// lines. The fits give every corner's covariance: the residual scatter of
// its edges (noise against contrast), their length in pixels (how many
// points and how long a lever) and the angle between them (an oblique view
// narrows it). Edge points are taken where the contrast is clear only, so an
// edge partly covered keeps the line of its visible part. Lens distortion
// is removed before the line fits (lines stay straight only without it).
//
// Works for families whose black square is framed by a one-cell white
// border (tag36h11, tag25h9, tag16h5); other layouts are not refined.
// Pure function of its inputs; thread-safe.
#include <Eigen/Core>
#include <array>
#include <optional>

#include "tracker/camera_model.hpp"
#include "tracker/gray_image.hpp"

namespace wandrec::tracker {

struct RefinedCorners {
  std::array<Eigen::Vector2d, 4> px;   // pixels, OpenCV convention
  std::array<Eigen::Matrix2d, 4> cov;  // px^2
};

// `corners`: the detector's corners of one tag (OpenCV convention, in the
// order of CubeModel::tag_corner); `black_cells`: cells across the black
// square (the family's width_at_border). nullopt when an edge gives too
// few clear points, two edges are nearly parallel, or a refined corner
// lies far from the detected one (then the detection's corners stand).
std::optional<RefinedCorners> refine_corners(const GrayImage& image, const CameraModel& camera,
                                             const std::array<std::array<double, 2>, 4>& corners,
                                             int black_cells);

}  // namespace wandrec::tracker
