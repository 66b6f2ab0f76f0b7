// SPDX-License-Identifier: MIT
// Sample CSV reading/writing: columns, Euler/quaternion, errors with file:line:col.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>

#include "common/number_format.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/orientation.hpp"

using namespace wandrec::pipeline;

namespace {
std::string error_of(const std::string& text) {
  try {
    parse_samples_csv(text, "in.csv");
  } catch (const wandrec::InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(Csv, ReadsRequiredColumnsInAnyOrderAndIgnoresUnknown) {
  const Samples s = parse_samples_csv("x, t ,foo,z,y\n1,0,zz,3,2\n4,0.5,q,6,5\n", "a.csv");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].t, 0.5);
  EXPECT_EQ(s[1].p, Eigen::Vector3d(4, 5, 6));
  EXPECT_TRUE(s[0].q.isApprox(Eigen::Quaterniond::Identity()));
}

TEST(Csv, SkipsCommentsBlankLinesAndCarriageReturns) {
  const Samples s =
      parse_samples_csv("# recorded\r\nt,x,y,z\r\n\r\n0,1,2,3\r\n# mid\n1,1,2,3\n", "a");
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[1].t, 1.0);
}

TEST(Csv, EulerAnglesBecomeTheQuaternionOfTheConvention) {
  const Samples s = parse_samples_csv("t,x,y,z,rx,ry,rz\n0,0,0,0,0.3,-0.2,1.1\n", "a");
  const Eigen::Quaterniond expect = Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX());
  EXPECT_NEAR(angle_between(s[0].q, expect), 0.0, 1e-12);
  EXPECT_TRUE(euler_from_quaternion(s[0].q).isApprox(Eigen::Vector3d(0.3, -0.2, 1.1), 1e-12));
}

TEST(Csv, QuaternionColumnsWinOverEuler) {
  const Samples s = parse_samples_csv("t,x,y,z,qw,qx,qy,qz,rx,ry,rz\n0,0,0,0,0,1,0,0,0,0,0\n", "a");
  EXPECT_NEAR(angle_between(s[0].q, Eigen::Quaterniond(0, 1, 0, 0)), 0.0, 1e-15);
}

TEST(Csv, ErrorsNameFileLineAndColumn) {
  EXPECT_EQ(error_of("t,x,y,z\n0,1,2,3\n1,1,abc,3\n"),
            "in.csv:3:5: column 'y': expected a finite number, got 'abc'");
  EXPECT_EQ(error_of("t,x,y,z\n0,1,2,3\n1,1,2\n"),
            "in.csv:3:6: expected 4 fields as in the header, got 3");
  EXPECT_EQ(error_of("t,x,y,z\n0,1,2,3\n1,1,2,3,4\n"),
            "in.csv:3:9: expected 4 fields as in the header, got 5");
  EXPECT_EQ(error_of("t,x,y,z\n0,1,2,3\n0,1,2,3\n"),
            "in.csv:3:1: time 0 does not increase (previous 0)");
  EXPECT_EQ(error_of("t,x,z\n0,1,2\n"),
            "in.csv:1:1: header lacks required column 'y' (need t,x,y,z; optional "
            "qw,qx,qy,qz or rx,ry,rz)");
  EXPECT_EQ(error_of("t,x,y,z,qw\n0,1,2,3,1\n"), "in.csv:1:1: quaternion needs all of qw,qx,qy,qz");
  EXPECT_EQ(error_of("t,x,y,z,qw,qx,qy,qz\n0,1,2,3,1,1,0,0\n"),
            "in.csv:2:9: quaternion is not of unit length (norm 1.4142135623730951)");
  EXPECT_EQ(error_of("t,x,y,z,qw,qx,qy,qz\n0,1,2,3,1e200,0,0,1e200\n"),
            "in.csv:2:9: quaternion is not of unit length (norm inf)");
  EXPECT_EQ(error_of("t,x,y,z\n0,nan,2,3\n"),
            "in.csv:2:3: column 'x': expected a finite number, got 'nan'");
  EXPECT_EQ(error_of(""), "in.csv:1:1: empty file: expected a header line");
  EXPECT_EQ(error_of("t,x,y,z\n"), "in.csv:1:1: no samples after the header");
  EXPECT_EQ(error_of("t,x,t,y,z\n"), "in.csv:1:5: column 't' appears twice");
  EXPECT_EQ(error_of("t,x,y,z\n1e10,1,2,3\n"),
            "in.csv:2:1: column 't': time 1e10 is beyond +-9.2e9 s");
  EXPECT_EQ(error_of("t,x,y,z\n-9e9,1,2,3\n9e9,1,2,3\n"),
            "in.csv:3:1: column 't': time 9e9 is too far from the first sample's");
  // Distinct as decimals, the same as doubles: still increasing.
  EXPECT_EQ(parse_samples_csv("t,x,y,z\n1700000000.0000001,0,0,0\n1700000000.0000002,0,0,0\n", "a")
                .size(),
            2u);
}

TEST(Csv, RecordingTimesKeepTheFilesDecimals) {
  // Epoch stamps 1/30 s apart to the microsecond: as doubles, t - t0 would
  // print like 0.23333311080932617.
  std::string text = "t,x,y,z\n";
  for (int k = 0; k < 40; ++k) {
    const long long us = 1700000000000000LL + 33333LL * k + (k % 3 == 2 ? 1 : 0);
    const std::string frac = std::to_string(us % 1000000);
    text += std::to_string(us / 1000000) + "." + std::string(6 - frac.size(), '0') + frac + "," +
            std::to_string(k) + ",0,0\n";
  }
  const Recording r = parse_recording_csv(text, "epoch.csv");
  EXPECT_EQ(r.start_ns, 1700000000000000000);
  ASSERT_EQ(r.samples.size(), 40u);
  for (int k = 0; k < 40; ++k) {
    const long us = 33333L * k + (k % 3 == 2 ? 1 : 0);
    EXPECT_EQ(r.samples[k].t, static_cast<double>(us) / 1e6) << k;
  }
  EXPECT_EQ(wandrec::format_double(r.samples[7].t), "0.233331");
  EXPECT_EQ(wandrec::format_double(r.samples[8].t), "0.266665");
  // read_samples_csv keeps the times as written.
  EXPECT_EQ(parse_samples_csv(text, "epoch.csv")[1].t, 1700000000.033333);
}

TEST(Csv, MissingFileIsAnError) {
  EXPECT_THROW(read_samples_csv("/nonexistent/x.csv"), wandrec::InputError);
}

TEST(Csv, WriteThenReadIsExact) {
  Samples s(3);
  for (int i = 0; i < 3; ++i) {
    auto& x = s[static_cast<std::size_t>(i)];
    x.t = 0.1 * i + 1.0 / 3.0;
    x.p = Eigen::Vector3d(std::numbers::pi * i, -1e-7 * i, 12345.678901234567);
    x.q = quaternion_from_euler({0.1 * i, -0.4, 2.0});
    x.v = Eigen::Vector3d(1, 2, 3) * i;
  }
  const auto path = std::filesystem::path(WANDREC_BINARY_DIR) / "tests" / "pipeline_csv_rt.csv";
  write_samples_csv(path, s);
  const Samples r = read_samples_csv(path);
  ASSERT_EQ(r.size(), s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_EQ(r[i].t, s[i].t);
    EXPECT_EQ(r[i].p, s[i].p);
    EXPECT_NEAR(angle_between(r[i].q, s[i].q), 0.0, 1e-15);
  }
  std::filesystem::remove(path);
}

// Both velocities of a keyframe: v_in arriving (v without a break), v leaving.
TEST(Csv, KeyframesFileHoldsBothVelocities) {
  Keyframes k(2);
  k[0].s.v = {1, 2, 3};
  k[1].index = 4;
  k[1].reason = KeyframeReason::Break;
  k[1].s.t = 0.5;
  k[1].s.v = {-4, 0.5, 6};
  k[1].v_in = Eigen::Vector3d(7, 8, -9);
  EXPECT_EQ(format_keyframes_csv(k, {false, false, true}),
            "index,reason,t,x,y,z,vx_in,vy_in,vz_in,vx_out,vy_out,vz_out\n"
            "0,first,0,0,0,0,1,2,3,1,2,3\n"
            "4,break,0.5,0,0,0,7,8,-9,-4,0.5,6\n");
}

TEST(Csv, KeyframesFileNamesIndexAndReason) {
  Keyframes k(2);
  k[0].index = 0;
  k[1].index = 7;
  k[1].reason = KeyframeReason::Inflection;
  k[1].s.t = 0.25;
  const std::string text = format_keyframes_csv(k, {true, false, false});
  EXPECT_EQ(text,
            "index,reason,t,x,y,z,qw,qx,qy,qz\n0,first,0,0,0,0,1,0,0,0\n"
            "7,inflection,0.25,0,0,0,1,0,0,0\n");
  // Readable as samples too (index and reason are ignored columns).
  EXPECT_EQ(parse_samples_csv(text, "k").size(), 2u);
}
