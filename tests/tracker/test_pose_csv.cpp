// Pose CSV: both orientation forms, exact round trip, errors at line:column.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tracker/pose_csv.hpp"

namespace wandrec::tracker {
namespace {

using ::testing::HasSubstr;

std::string error_of(const std::string& text) {
  try {
    parse_pose_csv(text, "p.csv");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no error";
}

TEST(PoseCsv, QuaternionAndRotationVectorForms) {
  const auto a =
      parse_pose_csv("t,x,y,z,qw,qx,qy,qz\n0,1,2,3,1,0,0,0\n# c\n\n0.5,4,5,6,0,0,0,1\n", "a");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_TRUE(a[1].p.isApprox(Eigen::Vector3d(4, 5, 6)));
  EXPECT_NEAR(std::abs(a[1].q.z()), 1.0, 1e-15);
  const auto b = parse_pose_csv("t,x,y,z,rx,ry,rz\n0,0,0,500,0,1.5707963267948966,0\n", "b");
  ASSERT_EQ(b.size(), 1u);
  // Rotation vector: 90 degrees about y maps x to -z.
  EXPECT_TRUE((b[0].q * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
}

TEST(PoseCsv, RoundTripIsExact) {
  pipeline::Samples s(3);
  for (int i = 0; i < 3; ++i) {
    s[static_cast<std::size_t>(i)].t = i / 30.0;
    s[static_cast<std::size_t>(i)].p = Eigen::Vector3d(0.1 * i, -1.0 / 3.0, 500.0 + i);
    s[static_cast<std::size_t>(i)].q =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d::UnitY()));
  }
  const auto r = parse_pose_csv(format_pose_csv(s), "r");
  ASSERT_EQ(r.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r[i].t, s[i].t);
    EXPECT_EQ(r[i].p, s[i].p);
    EXPECT_NEAR(r[i].q.angularDistance(s[i].q), 0.0, 1e-15);
  }
}

TEST(PoseCsv, ErrorsNameLineAndColumn) {
  EXPECT_THAT(error_of("t,x,y\n"), HasSubstr("p.csv:1:1: header"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz\n0,1,2,3,1,0,0\n"),
              HasSubstr("p.csv:2:1: expected 8 columns"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz\n0,1,abc,3,1,0,0,0\n"),
              HasSubstr("p.csv:2:5: not a finite number"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz\n0,1,2,3,2,0,0,0\n"),
              HasSubstr("p.csv:2:9: quaternion"));
  EXPECT_THAT(error_of("t,x,y,z,qw,qx,qy,qz\n1,1,2,3,1,0,0,0\n1,1,2,3,1,0,0,0\n"),
              HasSubstr("p.csv:3:1: t must increase"));
  EXPECT_THAT(error_of(""), HasSubstr("empty file"));
}

}  // namespace
}  // namespace wandrec::tracker
