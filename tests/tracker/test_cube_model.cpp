// SPDX-License-Identifier: MIT
// Cube model: geometry of the shipped wand and validation errors that name
// the key and its line.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/support/config_errors.hpp"
#include "tracker/cube_model.hpp"

namespace wandrec::tracker {
namespace {

using ::testing::HasSubstr;

CubeModel parse(const std::string& text) {
  toml::table t = parse_toml_text(text, "cube.toml");
  TomlReader r(t, "cube.toml");
  return cube_model_from_toml(r);
}

std::string error_of(const std::string& text) {
  return wandrec::test::config_error_of([&] { parse(text); });
}

TEST(CubeModel, ShippedWandIsTheStandardCube) {
  const CubeModel m = load_cube_model(std::string(WANDREC_SOURCE_DIR) + "/config/cube-50mm.toml");
  EXPECT_EQ(m.family, "tag36h11");
  EXPECT_DOUBLE_EQ(m.edge_mm, 50.0);
  EXPECT_DOUBLE_EQ(m.tag_size_mm, 40.0);
  ASSERT_EQ(m.faces.size(), 6u);
  const CubeModel d = default_cube_model();
  for (int id = 0; id < 6; ++id) {
    const CubeFace* f = m.face(id);
    ASSERT_NE(f, nullptr);
    const Eigen::Matrix3d R = f->cube_from_tag.linear();
    EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    // Tag z points into the cube; the tag centre is on the face.
    EXPECT_NEAR((R.col(2) + f->normal).norm(), 0.0, 1e-12);
    EXPECT_NEAR((f->cube_from_tag.translation() - 25.0 * f->normal).norm(), 0.0, 1e-12);
    // Tag top edge (-y) points along `up`.
    EXPECT_NEAR((-R.col(1) - f->up).norm(), 0.0, 1e-12);
    EXPECT_TRUE(f->cube_from_tag.isApprox(d.face(id)->cube_from_tag, 1e-12));
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d c = m.corner_in_cube(*f, k);
      EXPECT_NEAR(c.dot(f->normal), 25.0, 1e-12);  // on the face plane
      EXPECT_NEAR((c - 25.0 * f->normal).cwiseAbs().maxCoeff(), 20.0, 1e-12);
    }
  }
}

TEST(CubeModel, CornerOrderIsTheAprilTagOne) {
  const CubeModel m = default_cube_model();
  // Library order: (-s/2,+s/2), (+s/2,+s/2), (+s/2,-s/2), (-s/2,-s/2).
  EXPECT_TRUE(m.tag_corner(0).isApprox(Eigen::Vector3d(-20, 20, 0)));
  EXPECT_TRUE(m.tag_corner(1).isApprox(Eigen::Vector3d(20, 20, 0)));
  EXPECT_TRUE(m.tag_corner(2).isApprox(Eigen::Vector3d(20, -20, 0)));
  EXPECT_TRUE(m.tag_corner(3).isApprox(Eigen::Vector3d(-20, -20, 0)));
  // Face +x with up +z: tag x (right, seen from outside) is +y.
  EXPECT_TRUE(m.face(0)->cube_from_tag.linear().col(0).isApprox(Eigen::Vector3d::UnitY()));
}

TEST(CubeModel, FacesDefaultWhenAbsentAndOffsetsMove) {
  const CubeModel m = parse("edge_mm = 60\ntag_size_mm = 32\n");
  ASSERT_EQ(m.faces.size(), 6u);
  EXPECT_NEAR(m.face(4)->cube_from_tag.translation().z(), 30.0, 1e-12);
  const CubeModel o = parse(
      "edge_mm = 60\ntag_size_mm = 32\n[[faces]]\nid = 7\nnormal = \"-y\"\noffset_mm = [3.0, "
      "-2.0]\n");
  ASSERT_EQ(o.faces.size(), 1u);
  const CubeFace& f = o.faces[0];
  // Tag frame x = (-up) x (-normal) = -z x +y = +x for the -y face with up +z.
  EXPECT_TRUE(f.cube_from_tag.translation().isApprox(Eigen::Vector3d(3.0, -30.0, 2.0)));
}

TEST(CubeModel, DuplicateIdNamesKeyAndLine) {
  const std::string e = error_of(
      "family = \"tag36h11\"\n"
      "[[faces]]\nid = 3\nnormal = \"+x\"\n"
      "[[faces]]\nid = 3\nnormal = \"-x\"\n");
  EXPECT_THAT(e, HasSubstr("cube.toml:6:"));
  EXPECT_THAT(e, HasSubstr("faces[1].id"));
  EXPECT_THAT(e, HasSubstr("duplicate tag id 3"));
}

TEST(CubeModel, ImpossibleSizesNameKeyAndLine) {
  std::string e = error_of("edge_mm = 50\ntag_size_mm = 45\n");
  EXPECT_THAT(e, HasSubstr("cube.toml:2:"));
  EXPECT_THAT(e, HasSubstr("tag_size_mm"));
  EXPECT_THAT(e, HasSubstr("does not fit"));
  e = error_of("tag_size_mm = 10\nedge_mm = -5\n");
  EXPECT_THAT(e, HasSubstr("cube.toml:2:"));
  EXPECT_THAT(e, HasSubstr("edge_mm: edge_mm must be > 0"));
  e = error_of("tag_size_mm = 0\n");
  EXPECT_THAT(e, HasSubstr("cube.toml:1:"));
  EXPECT_THAT(e, HasSubstr("tag_size_mm"));
  e = error_of(
      "edge_mm = 50\ntag_size_mm = 30\n[[faces]]\nid = 1\nnormal = \"+z\"\noffset_mm = [10.0, "
      "0.0]\n");
  EXPECT_THAT(e, HasSubstr("cube.toml:6:"));
  EXPECT_THAT(e, HasSubstr("faces[0].offset_mm"));
}

TEST(CubeModel, OtherErrorsNameKeyAndLine) {
  EXPECT_THAT(error_of("family = \"tag99h1\"\n"),
              HasSubstr("cube.toml:1:10: family: unknown family"));
  EXPECT_THAT(error_of("edge = 50\n"), HasSubstr("edge"));
  EXPECT_THAT(error_of("[[faces]]\nid = 1\nnormal = \"+q\"\n"), HasSubstr("cube.toml:3:"));
  EXPECT_THAT(error_of("[[faces]]\nid = 1\nnormal = \"+z\"\nup = \"-z\"\n"),
              HasSubstr("cube.toml:4:"));
  EXPECT_THAT(error_of("[[faces]]\nid = 1\nnormal = \"+z\"\n[[faces]]\nid = 2\nnormal = \"+z\"\n"),
              HasSubstr("two tags on the same face"));
  EXPECT_THAT(error_of("[[faces]]\nid = 600\nnormal = \"+z\"\n"), HasSubstr("cube.toml:2:"));
  EXPECT_THAT(error_of("[[faces]]\nnormal = \"+z\"\n"), HasSubstr("missing key id"));
  EXPECT_THAT(error_of("[[faces]]\nid = 1\nnormal = \"+z\"\ncolour = 3\n"),
              HasSubstr("faces[0].colour"));
}

TEST(CubeModel, MissingFileIsAnError) {
  EXPECT_THROW(load_cube_model("/nonexistent/cube.toml"), InputError);
}

}  // namespace
}  // namespace wandrec::tracker
