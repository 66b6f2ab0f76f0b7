// SPDX-License-Identifier: MIT
// `wandrec track` and `wandrec calibrate` end to end, as processes: frames
// made by `wandrec render` from a known trajectory (or of a known grid
// through a known camera) go in, and what comes out is compared with that
// truth; every error exits with its documented code and names its cause.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "common/number_format.hpp"
#include "pipeline/io/csv.hpp"
#include "tests/support/programs.hpp"
#include "tests/tracker/tracker_fixtures.hpp"
#include "tracker/camera_model.hpp"
#include "tracker/frame_set.hpp"

namespace wandrec::tracker {
namespace {

namespace fs = std::filesystem;
using testing::angle_deg;
using testing::pose;
using testing::rot;
using wandrec::test::run_command;
using wandrec::test::shell_quote;

// CLI11's exit codes (CLI::ExitCodes) for a bad command line.
constexpr int kValidationError = 105;  // an option's check failed
constexpr int kRequiredError = 106;    // a required option is missing

const std::string kCube = std::string(WANDREC_SOURCE_DIR) + "/config/cube-50mm.toml";
const std::string kCamera = std::string(WANDREC_SOURCE_DIR) + "/config/camera-640x480.toml";

struct TempDir {
  explicit TempDir(const std::string& tag) {
    const fs::path base = fs::path(WANDREC_BINARY_DIR) / "test-tmp";
    fs::create_directories(base);
    std::string tmpl = (base / (tag + "-XXXXXX")).string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed for " + tmpl);
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path path;
};

wandrec::test::CommandResult wandrec_cli(const std::string& args) {
  return run_command(wandrec::test::program_command("tools/wandrec") + " " + args);
}

std::string q(const fs::path& p) {
  return shell_quote(p.string());
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

// Poses as the CSV `wandrec render` reads (t,x,y,z,qw,qx,qy,qz; s, mm).
std::string trajectory_csv(const std::vector<double>& t, const std::vector<Eigen::Isometry3d>& T) {
  std::string out = "t,x,y,z,qw,qx,qy,qz\n";
  for (std::size_t i = 0; i < T.size(); ++i) {
    const Eigen::Quaterniond qq(T[i].linear());
    const Eigen::Vector3d p = T[i].translation();
    for (double v : {t[i], p.x(), p.y(), p.z(), qq.w(), qq.x(), qq.y()})
      out += format_double(v) + ",";
    out += format_double(qq.z()) + "\n";
  }
  return out;
}

// n frames of the tracker tests' moving loop.
std::vector<Eigen::Isometry3d> loop(int n) {
  std::vector<Eigen::Isometry3d> T;
  for (int i = 0; i < n; ++i) T.push_back(testing::moving(i, n));
  return T;
}

// Renders `truth` (times t0 + i/30 s) through `camera` into dir/frames,
// tracks it with `wandrec track`, and checks every pose against the truth.
// The bounds are the tracker's accuracy goal for a 50 mm cube at 0.5 m
// (docs/tracking.md: under 1 mm RMS; orientation under 0.5 degrees RMS),
// with the worst frame allowed twice that.
void render_track_compare(const fs::path& dir, const std::string& camera,
                          const std::vector<Eigen::Isometry3d>& truth, double t0) {
  std::vector<double> t;
  for (std::size_t i = 0; i < truth.size(); ++i) t.push_back(t0 + static_cast<double>(i) / 30.0);
  write_text(dir / "truth.csv", trajectory_csv(t, truth));
  const auto render = wandrec_cli("render --trajectory " + q(dir / "truth.csv") + " --cube " +
                                  q(kCube) + " --camera " + q(camera) + " --out " +
                                  q(dir / "frames") + " --noise 4 --blur 0.6 --supersample 2");
  ASSERT_EQ(render.status, 0) << render.out;
  const auto track = wandrec_cli("track --frames " + q(dir / "frames") + " --cube " + q(kCube) +
                                 " --camera " + q(camera) + " --out " + q(dir / "poses.csv"));
  ASSERT_EQ(track.status, 0) << track.out;
  EXPECT_NE(track.out.find("track: " + std::to_string(truth.size()) + " frames, " +
                           std::to_string(truth.size()) + " poses"),
            std::string::npos)
      << track.out;
  EXPECT_NE(track.out.find("gaps: 0 (0 frames without tags"), std::string::npos) << track.out;
  std::ifstream header_in(dir / "poses.csv");
  std::string header;
  std::getline(header_in, header);
  EXPECT_EQ(header, "t,x,y,z,qw,qx,qy,qz");
  const pipeline::Samples got = pipeline::read_samples_csv(dir / "poses.csv");
  ASSERT_EQ(got.size(), truth.size());
  double sq = 0.0, worst = 0.0, asq = 0.0, aworst = 0.0;
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].t, t[i]) << i;  // the frame's own time, to the last bit
    const double e = (got[i].p - truth[i].translation()).norm();
    const double a = angle_deg(got[i].q, Eigen::Quaterniond(truth[i].linear()));
    sq += e * e;
    asq += a * a;
    worst = std::max(worst, e);
    aworst = std::max(aworst, a);
  }
  const double n = static_cast<double>(got.size());
  const double rms = std::sqrt(sq / n), arms = std::sqrt(asq / n);
  std::cout << "[track cli] " << got.size() << " poses: position RMS " << rms << " mm, max "
            << worst << " mm; orientation RMS " << arms << " deg, max " << aworst << " deg\n";
  EXPECT_LT(rms, 1.0);
  EXPECT_LT(worst, 2.0);
  EXPECT_LT(arms, 0.5);
  EXPECT_LT(aworst, 1.0);
}

TEST(TrackCli, RenderedFramesGiveTheRenderedPoses) {
  TempDir tmp("track-cli");
  render_track_compare(tmp.path, kCamera, loop(16), 12.25);
}

// With [world_from_camera], render takes world poses and track must give
// them back in the world frame (not the camera's: 300 mm and 30 degrees off).
TEST(TrackCli, ACameraPlacedInTheWorldGivesWorldPoses) {
  TempDir tmp("track-cli");
  const Eigen::Isometry3d world_from_camera = pose({100, -250, 80}, rot(30, {0, 0, 1}));
  const Eigen::Quaterniond wq(world_from_camera.linear());
  std::string toml;
  {
    std::ifstream in(kCamera);
    std::ostringstream ss;
    ss << in.rdbuf();
    toml = ss.str();
  }
  toml += "\n[world_from_camera]\nposition_mm = [100, -250, 80]\nquaternion = [" +
          format_double(wq.w()) + ", " + format_double(wq.x()) + ", " + format_double(wq.y()) +
          ", " + format_double(wq.z()) + "]\n";
  write_text(tmp.path / "camera.toml", toml);
  std::vector<Eigen::Isometry3d> world;
  for (const auto& T : loop(8)) world.push_back(world_from_camera * T);
  render_track_compare(tmp.path, (tmp.path / "camera.toml").string(), world, 0.0);
}

TEST(TrackCli, ErrorsExitWithTheirCodeAndNameTheCause) {
  TempDir tmp("track-cli");
  // Blank frames: no pose in any, exit 3.
  fs::create_directories(tmp.path / "blank");
  write_png(tmp.path / "blank" / "a.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  write_png(tmp.path / "blank" / "b.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(30)));
  write_text(tmp.path / "blank" / "frames.csv", "t,file\n0.0,a.png\n0.5,b.png\n");
  const std::string common =
      " --cube " + q(kCube) + " --camera " + q(kCamera) + " --out " + q(tmp.path / "p.csv");
  auto r = wandrec_cli("track --frames " + q(tmp.path / "blank") + common);
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("wandrec: track: no pose in any of the 2 frames"), std::string::npos)
      << r.out;
  {
    std::ifstream in(tmp.path / "p.csv");
    std::ostringstream text;
    text << in.rdbuf();
    EXPECT_EQ(text.str(), "t,x,y,z,qw,qx,qy,qz\n");  // the header only
  }
  fs::remove(tmp.path / "p.csv");

  // A frame of another size than the camera model's: exit 1, naming both.
  fs::create_directories(tmp.path / "small");
  write_png(tmp.path / "small" / "a.png", cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  write_text(tmp.path / "small" / "frames.csv", "t,file\n0.0,a.png\n");
  r = wandrec_cli("track --frames " + q(tmp.path / "small") + common);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("a.png is 320x240, the camera model " + kCamera + " is 640x480"),
            std::string::npos)
      << r.out;

  // A camera model with a bad value: exit 1, file:line: key.
  write_text(tmp.path / "bad-camera.toml",
             "width = 640\nheight = 480\nfx = -600.0\nfy = 600.0\ncx = 319.5\ncy = 239.5\n");
  r = wandrec_cli("track --frames " + q(tmp.path / "blank") + " --cube " + q(kCube) + " --camera " +
                  q(tmp.path / "bad-camera.toml") + " --out " + q(tmp.path / "p.csv"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("bad-camera.toml:3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fx"), std::string::npos) << r.out;

  // The command line: a missing option, a missing directory, a value out of range.
  r = wandrec_cli("track --frames " + q(tmp.path / "blank") + " --cube " + q(kCube) + " --camera " +
                  q(kCamera));
  EXPECT_EQ(r.status, kRequiredError) << r.out;
  EXPECT_NE(r.out.find("--out is required"), std::string::npos) << r.out;
  r = wandrec_cli("track --frames " + q(tmp.path / "nowhere") + common);
  EXPECT_EQ(r.status, kValidationError) << r.out;
  EXPECT_NE(r.out.find("nowhere"), std::string::npos) << r.out;
  r = wandrec_cli("track --frames " + q(tmp.path / "blank") + common + " --decimate 9");
  EXPECT_EQ(r.status, kValidationError) << r.out;
  EXPECT_NE(r.out.find("--decimate"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(tmp.path / "p.csv"));  // no other error wrote a pose file
}

// A 4x5 grid of 30 mm tags (render's and calibrate's default) rendered by
// `wandrec render --grid` through a camera with distortion; `wandrec
// calibrate` must recover it. Bounds: what tracking needs of a calibration,
// the model projecting within 1 px of the truth over the part of the image
// the views' grid corners cover (the central 58 % x 55 %; outside it the
// distortion is extrapolated), as the tracker rejects poses over 3 px RMS
// and its corners carry about 0.5 px of noise; and each parameter within
// what 0.17 px of corner noise on 640 corners leaves: focal lengths 0.5 %,
// principal point 2 px, k1 0.03.
TEST(CalibrateCli, ARenderedGridGivesTheCamerasIntrinsics) {
  TempDir tmp("calibrate-cli");
  CameraModel truth;
  truth.fx = 612.0;
  truth.fy = 606.0;
  truth.cx = 324.2;
  truth.cy = 236.7;
  truth.dist = {-0.12, 0.05, 0.0, 0.0, 0.0};
  write_text(tmp.path / "truth.toml", camera_model_to_toml(truth));
  const auto views = testing::calibration_views();
  std::vector<double> t;
  for (std::size_t i = 0; i < views.size(); ++i) t.push_back(static_cast<double>(i));
  write_text(tmp.path / "views.csv", trajectory_csv(t, views));
  auto r = wandrec_cli("render --grid --trajectory " + q(tmp.path / "views.csv") + " --camera " +
                       q(tmp.path / "truth.toml") + " --out " + q(tmp.path / "grid") +
                       " --noise 1.5 --supersample 2");
  ASSERT_EQ(r.status, 0) << r.out;
  r = wandrec_cli("calibrate --frames " + q(tmp.path / "grid") + " --out " +
                  q(tmp.path / "camera.toml"));
  ASSERT_EQ(r.status, 0) << r.out;
  std::cout << r.out;
  EXPECT_NE(r.out.find("calibrate: 8 of 8 views used, 640 corners"), std::string::npos) << r.out;
  const CameraModel c = load_camera_model(tmp.path / "camera.toml");
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_NEAR(c.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(c.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_NEAR(c.cx, truth.cx, 2.0);
  EXPECT_NEAR(c.cy, truth.cy, 2.0);
  EXPECT_NEAR(c.dist[0], truth.dist[0], 0.03);
  EXPECT_EQ(c.dist[4], 0.0);  // k3 is fixed without --k3
  double worst = 0.0;
  for (double x : {-150.0, -75.0, 0.0, 75.0, 150.0})  // mm at 0.5 m: up to 184 px from the centre
    for (double y : {-110.0, -55.0, 0.0, 55.0, 110.0}) {  // and up to 133 px
      const Eigen::Vector3d p(x, y, 500.0);
      worst = std::max(worst, (c.project(p) - truth.project(p)).norm());
    }
  std::cout << "[calibrate cli] worst projection difference " << worst << " px\n";
  EXPECT_LT(worst, 1.0);
}

TEST(CalibrateCli, ErrorsExitWithTheirCodeAndNameTheCause) {
  TempDir tmp("calibrate-cli");
  const std::string out = " --out " + q(tmp.path / "camera.toml");
  // A directory without images: exit 2.
  fs::create_directories(tmp.path / "empty");
  auto r = wandrec_cli("calibrate --frames " + q(tmp.path / "empty") + out);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("wandrec: calibrate: no images in " + (tmp.path / "empty").string()),
            std::string::npos)
      << r.out;
  // Images that show no grid: exit 1, saying how many views are needed.
  fs::create_directories(tmp.path / "blank");
  for (const char* name : {"a.png", "b.png", "c.png"})
    write_png(tmp.path / "blank" / name, cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  r = wandrec_cli("calibrate --frames " + q(tmp.path / "blank") + out);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("only 0 of 3 images show at least 4 grid tags; need 3 or more such views"),
            std::string::npos)
      << r.out;
  // Images of two sizes: exit 1, naming the image.
  write_png(tmp.path / "blank" / "d.png", cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  r = wandrec_cli("calibrate --frames " + q(tmp.path / "blank") + out);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("image 3 is 320x240, the first is 640x480"), std::string::npos) << r.out;
  // The command line.
  r = wandrec_cli("calibrate --frames " + q(tmp.path / "blank"));
  EXPECT_EQ(r.status, kRequiredError) << r.out;
  EXPECT_NE(r.out.find("--out is required"), std::string::npos) << r.out;
  r = wandrec_cli("calibrate --frames " + q(tmp.path / "blank") + out + " --rows 0");
  EXPECT_EQ(r.status, kValidationError) << r.out;
  EXPECT_NE(r.out.find("--rows"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(tmp.path / "camera.toml"));
}

}  // namespace
}  // namespace wandrec::tracker
