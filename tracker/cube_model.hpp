// SPDX-License-Identifier: MIT
#pragma once
// The wand: a cube with AprilTags on its faces. Cube frame: origin at the
// cube centre, axes along the cube edges. Each tag has a frame as the
// AprilTag library defines it: origin at the tag centre, x along the bitmap's
// columns (right), y along its rows (down), z into the cube (x × y). Detection
// corners 0..3 are at (-s/2,+s/2), (+s/2,+s/2), (+s/2,-s/2), (-s/2,-s/2) in
// that frame (s = tag_size_mm, the black square's edge). A plain value type.
//
// TOML (config/cube-50mm.toml):
//   family = "tag36h11"      # AprilTag family
//   tag_size_mm = 40.0       # edge of the black square
//   edge_mm = 50.0           # cube edge
//   [[faces]]                # optional; absent = ids 0..5 on +x,-x,+y,-y,+z,-z
//   id = 0
//   normal = "+x"            # which face: outward normal axis
//   up = "+z"                # cube axis the tag's top edge points to (default
//                            # +z for side faces, +y for the ±z faces)
//   offset_mm = [0.0, 0.0]   # tag centre offset from the face centre (tag x, y)
#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "common/toml_reader.hpp"

namespace wandrec::tracker {

struct CubeFace {
  int id = 0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // outward, a cube axis
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();      // tag top direction, a cube axis
  Eigen::Vector2d offset_mm = Eigen::Vector2d::Zero();
  Eigen::Isometry3d cube_from_tag = Eigen::Isometry3d::Identity();  // derived
};

struct CubeModel {
  std::string family = "tag36h11";
  double tag_size_mm = 40.0;
  double edge_mm = 50.0;
  std::vector<CubeFace> faces;

  // Face with this tag id, or nullptr.
  const CubeFace* face(int id) const;
  // Detection corner k (0..3) of a tag, in its tag frame / in the cube frame.
  Eigen::Vector3d tag_corner(int k) const;
  Eigen::Vector3d corner_in_cube(const CubeFace& f, int k) const;
};

// Standard cube: ids 0..5 on +x, -x, +y, -y, +z, -z, tags centred.
CubeModel default_cube_model(double edge_mm = 50.0, double tag_size_mm = 40.0,
                             const std::string& family = "tag36h11");

// Computes cube_from_tag of every face and checks the model. Throws
// std::invalid_argument naming the problem (duplicate id, sizes...).
void finalize_cube_model(CubeModel& m);

// Reads the keys above from `r` (and calls r.finish()); errors are
// InputError "file:line:col: key: message".
CubeModel cube_model_from_toml(wandrec::TomlReader& r);
CubeModel load_cube_model(const std::filesystem::path& path);

}  // namespace wandrec::tracker
