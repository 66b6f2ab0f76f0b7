// SPDX-License-Identifier: MIT
// The BVH output parsed as the format defines it (HIERARCHY with one ROOT,
// OFFSET, CHANNELS, End Site; MOTION with Frames, Frame Time and one line
// of channel values per frame), the joint's transform rebuilt from the
// channels (position, then Rz * Rx * Ry in degrees) and compared with the
// curve turned to +Y up, in metres: within 1e-3 mm and 1e-4 deg.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "cases.hpp"
#include "emit/emit.hpp"
#include "pipeline/bezier.hpp"

namespace wandrec::emit::testing {
namespace {

struct Bvh {
  std::string root;
  std::vector<std::string> channels;
  std::size_t frames = 0;
  double frame_time = 0;
  std::vector<std::vector<double>> motion;
  double end_site_y = 0;
};

Bvh parse_bvh(const std::string& text) {
  Bvh b;
  std::istringstream in(text);
  std::string w;
  auto expect = [&](const std::string& want) {
    in >> w;
    EXPECT_EQ(w, want);
  };
  expect("HIERARCHY");
  expect("ROOT");
  in >> b.root;
  expect("{");
  expect("OFFSET");
  for (int i = 0; i < 3; ++i) {
    double v = 1;
    in >> v;
    EXPECT_EQ(v, 0.0);
  }
  expect("CHANNELS");
  int n = 0;
  in >> n;
  EXPECT_EQ(n, 6);
  for (int i = 0; i < n; ++i) {
    in >> w;
    b.channels.push_back(w);
  }
  expect("End");
  expect("Site");
  expect("{");
  expect("OFFSET");
  double x, z;
  in >> x >> b.end_site_y >> z;
  expect("}");
  expect("}");
  expect("MOTION");
  expect("Frames:");
  in >> b.frames;
  expect("Frame");
  expect("Time:");
  in >> b.frame_time;
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::vector<double> row;
    for (double v; ls >> v;) row.push_back(v);
    EXPECT_TRUE(ls.eof()) << "not a number in: " << line;
    b.motion.push_back(row);
  }
  return b;
}

Eigen::Matrix3d zxy(double z_deg, double x_deg, double y_deg) {
  const double k = std::numbers::pi / 180.0;
  return (Eigen::AngleAxisd(z_deg * k, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(x_deg * k, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(y_deg * k, Eigen::Vector3d::UnitY()))
      .toRotationMatrix();
}

TEST(EmitBvh, StructureAndChannelsReproduceTheCurve) {
  double worst_p = 0, worst_q = 0;
  for (auto in : all_cases()) {
    for (Frame frame : {Frame::Camera, Frame::World}) {
      in.frame = frame;
      in.bvh_rate_hz = frame == Frame::Camera ? 60.0 : 120.0;
      in.mesh.edge_mm = 64.0;
      const Bvh b = parse_bvh(render_bvh(in));
      EXPECT_EQ(b.root, in.name);
      EXPECT_EQ(b.channels, (std::vector<std::string>{"Xposition", "Yposition", "Zposition",
                                                      "Zrotation", "Xrotation", "Yrotation"}));
      EXPECT_DOUBLE_EQ(b.end_site_y, 0.032);
      const double t0 = in.keyframes.front().s.t, t1 = in.keyframes.back().s.t;
      EXPECT_EQ(b.frames, static_cast<std::size_t>(std::floor((t1 - t0) * in.bvh_rate_hz)) + 1);
      EXPECT_DOUBLE_EQ(b.frame_time, 1.0 / in.bvh_rate_hz);
      ASSERT_EQ(b.motion.size(), b.frames) << in.name;
      const Eigen::Matrix3d C = yup_from_input(frame);
      const Eigen::Vector3d base = in.relative ? in.origin : Eigen::Vector3d::Zero();
      double ep = 0, eq = 0;
      for (std::size_t i = 0; i < b.frames; ++i) {
        const auto& row = b.motion[i];
        ASSERT_EQ(row.size(), 6u);
        const auto c =
            pipeline::evaluate(in.keyframes, t0 + static_cast<double>(i) / in.bvh_rate_hz);
        const Eigen::Vector3d p(row[0], row[1], row[2]);
        ep = std::max(ep, (p * 1000.0 - C * (base + c.p)).norm());
        const Eigen::Quaterniond q(zxy(row[3], row[4], row[5]));
        eq = std::max(eq, q.angularDistance(Eigen::Quaterniond(C) * c.q) * 180 / std::numbers::pi);
        if (i > 0) {  // no channel jumps by a turn between frames
          for (int k = 3; k < 6; ++k) EXPECT_LT(std::abs(row[k] - b.motion[i - 1][k]), 180.0);
        }
      }
      EXPECT_LT(ep, 1e-3) << in.name;
      EXPECT_LT(eq, 1e-4) << in.name;
      worst_p = std::max(worst_p, ep);
      worst_q = std::max(worst_q, eq);
    }
  }
  std::printf("BVH channels vs curve: max %.3g mm, %.3g deg\n", worst_p, worst_q);
}

TEST(EmitBvh, AWrongRotationOrderIsSeen) {
  // Reading the channels as X * Y * Z (a common mistake) misses by far.
  const auto in = crescent_case();
  const Bvh b = parse_bvh(render_bvh(in));
  const double k = std::numbers::pi / 180.0;
  double worst = 0;
  for (std::size_t i = 0; i < b.frames; ++i) {
    const auto& r = b.motion[i];
    const Eigen::Quaterniond wrong(Eigen::AngleAxisd(r[4] * k, Eigen::Vector3d::UnitX()) *
                                   Eigen::AngleAxisd(r[5] * k, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(r[3] * k, Eigen::Vector3d::UnitZ()));
    const auto c = pipeline::evaluate(in.keyframes, in.keyframes.front().s.t + i / 60.0);
    worst =
        std::max(worst, wrong.angularDistance(Eigen::Quaterniond(yup_from_input(in.frame)) * c.q));
  }
  EXPECT_GT(worst / k, 5.0);
}

}  // namespace
}  // namespace wandrec::emit::testing
