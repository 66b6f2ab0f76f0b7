// SPDX-License-Identifier: MIT
#pragma once
// Pinhole camera with OpenCV's distortion model (k1 k2 p1 p2 k3) and image
// size. Pixel coordinates follow OpenCV: the centre of pixel (0,0) is at
// (0,0). Camera frame: x right, y down, z forward (optical axis). The
// optional world_from_camera pose puts tracked poses in a world frame
// (millimetres). A plain value type.
//
// TOML (config/camera-640x480.toml):
//   width = 640
//   height = 480
//   fx = 600.0
//   fy = 600.0
//   cx = 319.5
//   cy = 239.5
//   distortion = [0.0, 0.0, 0.0, 0.0, 0.0]   # k1 k2 p1 p2 k3 (optional)
//   [world_from_camera]                      # optional
//   position_mm = [0.0, 0.0, 0.0]            # camera centre in the world
//   quaternion = [1.0, 0.0, 0.0, 0.0]        # w x y z, world <- camera
#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <optional>
#include <string>

#include "common/toml_reader.hpp"

namespace wandrec::tracker {

struct CameraModel {
  double fx = 600.0;
  double fy = 600.0;
  double cx = 319.5;
  double cy = 239.5;
  std::array<double, 5> dist{0.0, 0.0, 0.0, 0.0, 0.0};  // k1 k2 p1 p2 k3
  int width = 640;
  int height = 480;
  std::optional<Eigen::Isometry3d> world_from_camera;

  bool has_distortion() const;
  // Projects a point in the camera frame (z > 0) with distortion.
  Eigen::Vector2d project(const Eigen::Vector3d& p_camera) const;
};

CameraModel camera_model_from_toml(wandrec::TomlReader& r);
CameraModel load_camera_model(const std::filesystem::path& path);
// TOML text that camera_model_from_toml reads back exactly (round-trip
// numbers); `comment` lines (without '#') go on top.
std::string camera_model_to_toml(const CameraModel& c, const std::string& comment = "");

}  // namespace wandrec::tracker
