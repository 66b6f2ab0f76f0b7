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
#include <regex>
#include <sstream>

#include "common/number_format.hpp"
#include "pipeline/io/csv.hpp"
#include "tests/support/programs.hpp"
#include "tests/tracker/intrinsics_bounds.hpp"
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

// A bad command line exits 2 (tools/main.cpp), whichever CLI11 error it is:
// an option's check failed, a required option is missing, two options that
// exclude each other.
constexpr int kValidationError = 2;
constexpr int kRequiredError = 2;
constexpr int kExcludesError = 2;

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
  const std::string args = "track --frames " + q(dir / "frames") + " --cube " + q(kCube) +
                           " --camera " + q(camera) + " --stats --out ";
  const auto track = wandrec_cli(args + q(dir / "poses.csv"));
  ASSERT_EQ(track.status, 0) << track.out;
  // --stats: the time per frame and where the tags were searched. In the
  // cube's region but for the first frame (no pose to predict from yet),
  // or the whole frame every time with --full-frame.
  const std::regex searched(
      R"(searched: (\d+) frames in the cube's region, (\d+) whole \((\d+) fell)");
  const std::regex ms(R"(ms per frame: detect ([0-9.]+), pose ([0-9.]+), total ([0-9.]+))");
  const std::regex kpx(R"(([0-9.]+) kpx per frame after decimation)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(track.out, m, searched)) << track.out;
  const std::size_t frames = truth.size();
  EXPECT_EQ(std::stoul(m[1]) + std::stoul(m[2]), frames) << track.out;
  EXPECT_GE(std::stoul(m[1]), frames - 2) << track.out;
  const double whole_frames = std::stod(m[2]);
  ASSERT_TRUE(std::regex_search(track.out, m, ms)) << track.out;
  EXPECT_GT(std::stod(m[1]), 0.0);
  EXPECT_GE(std::stod(m[3]), std::stod(m[1]));
  const auto full = wandrec_cli(args + q(dir / "poses-full.csv") + " --full-frame");
  ASSERT_EQ(full.status, 0) << full.out;
  ASSERT_TRUE(std::regex_search(full.out, m, searched)) << full.out;
  EXPECT_EQ(std::stoul(m[1]), 0u) << full.out;
  EXPECT_EQ(std::stoul(m[2]), frames) << full.out;
  // A region search covers a fraction of the pixels of a whole frame's.
  ASSERT_TRUE(std::regex_search(full.out, m, kpx)) << full.out;
  const double whole_kpx = std::stod(m[1]);
  ASSERT_TRUE(std::regex_search(track.out, m, kpx)) << track.out;
  const double all = static_cast<double>(frames);
  const double per_region =
      (std::stod(m[1]) * all - whole_frames * whole_kpx) / (all - whole_frames);
  EXPECT_GT(per_region, 0.0) << track.out << full.out;
  EXPECT_LT(per_region, 0.5 * whole_kpx) << track.out << full.out;
  EXPECT_EQ(pipeline::read_samples_csv(dir / "poses-full.csv").size(), frames);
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
// calibrate` must recover it (bounds: tests/tracker/intrinsics_bounds.hpp).
TEST(CalibrateCli, ARenderedGridGivesTheCamerasIntrinsics) {
  TempDir tmp("calibrate-cli");
  const CameraModel truth = testing::calibration_truth();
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
  testing::expect_intrinsics_near(c, truth);
  EXPECT_EQ(c.dist[4], 0.0);  // k3 is fixed without --k3
  std::cout << "[calibrate cli] worst projection difference "
            << testing::worst_projection_px(c, truth) << " px\n";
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

// The pose of a camera at `eye` (world, mm) looking at `target`, image rows
// pointing down toward the floor (world +Z is up): world_from_camera.
Eigen::Isometry3d camera_looking_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = (-Eigen::Vector3d::UnitZ()).cross(z).normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The camera file with `world_from_camera` as its [world_from_camera].
std::string camera_toml_placed(const Eigen::Isometry3d& world_from_camera) {
  CameraModel c = load_camera_model(kCamera);
  c.world_from_camera = world_from_camera;
  return camera_model_to_toml(c);
}

// What `calibrate world` wrote against the truth: the rotation and the
// translation of world_from_camera, and the height over the computed floor
// of points on the true floor up to 300 mm from the origin.
struct WorldError {
  double rotation_deg = 0.0, translation_mm = 0.0, floor_mm = 0.0;
};

WorldError world_error(const Eigen::Isometry3d& got, const Eigen::Isometry3d& want,
                       const Eigen::Isometry3d& true_world_from_camera) {
  WorldError e;
  e.rotation_deg = angle_deg(Eigen::Quaterniond(got.linear()), Eigen::Quaterniond(want.linear()));
  e.translation_mm = (got.translation() - want.translation()).norm();
  for (double x : {-300.0, 0.0, 300.0})
    for (double y : {-300.0, 0.0, 300.0}) {
      const Eigen::Vector3d p = got * true_world_from_camera.inverse() * Eigen::Vector3d(x, y, 0);
      e.floor_mm = std::max(e.floor_mm, std::abs(p.z()));
    }
  return e;
}

// An 80 mm tag (id 7) lies on the floor 40 mm and -30 mm off the true
// origin, turned 25 degrees; a camera 0.55 m above the floor looks down at
// it from 0.78 m away. `calibrate world` must give the tag's frame:
// world_from_camera = tag_pose^-1 * truth. Bounds: the single-tag pose at
// this size and range (60 px across, 2 grey levels of noise) is good to
// about 0.3 degrees of tilt, which moves the camera centre by 4 mm at 0.78 m
// and a floor point 300 mm out by 1.6 mm; the bounds are twice that.
TEST(CalibrateWorldCli, AFloorTagGivesItsFrameAsTheWorld) {
  TempDir tmp("calibrate-world");
  const Eigen::Isometry3d truth = camera_looking_at({-250, -500, 550}, {20, 0, 0});
  write_text(tmp.path / "truth.toml", camera_toml_placed(truth));
  const Eigen::Isometry3d tag_pose = pose({40, -30, 0}, rot(25, {0, 0, 1}));
  // The grid target's printed side faces its -z: face up on the floor.
  write_text(tmp.path / "tag.csv",
             trajectory_csv({0.0}, {tag_pose * pose({0, 0, 0}, rot(180, {1, 0, 0}))}));
  auto r = wandrec_cli(
      "render --grid --grid-rows 1 --grid-cols 1 --grid-tag-size 80 "
      "--grid-first-id 7 --trajectory " +
      q(tmp.path / "tag.csv") + " --camera " + q(tmp.path / "truth.toml") + " --out " +
      q(tmp.path / "frames") + " --noise 2 --blur 0.6 --supersample 2");
  ASSERT_EQ(r.status, 0) << r.out;
  // The camera file to update: comments, the intrinsics and a stale
  // [world_from_camera] that must be replaced, everything else kept.
  const std::string intrinsics = read_text(kCamera);
  const std::string stale =
      "\n[world_from_camera]\nposition_mm = [1, 2, 3]\nquaternion = [1, 0, 0, 0]\n";
  write_text(tmp.path / "camera.toml", intrinsics + stale);
  r = wandrec_cli("calibrate world --camera " + q(tmp.path / "camera.toml") + " --frames " +
                  q(tmp.path / "frames") + " --tag-size 80");
  ASSERT_EQ(r.status, 0) << r.out;
  std::cout << r.out;
  EXPECT_NE(r.out.find("calibrate world: tag 7 (tag36h11, 80 mm)"), std::string::npos) << r.out;
  const std::string written = read_text(tmp.path / "camera.toml");
  EXPECT_EQ(written.substr(0, intrinsics.size()), intrinsics);  // the rest of the file as it was
  EXPECT_EQ(written.find("[1, 2, 3]"), std::string::npos) << written;
  const CameraModel c = load_camera_model(tmp.path / "camera.toml");
  ASSERT_TRUE(c.world_from_camera.has_value());
  const WorldError e = world_error(*c.world_from_camera, tag_pose.inverse() * truth, truth);
  std::cout << "[calibrate world, tag] rotation " << e.rotation_deg << " deg, translation "
            << e.translation_mm << " mm, floor points within " << e.floor_mm << " mm of z=0\n";
  EXPECT_LT(e.rotation_deg, 0.6);
  EXPECT_LT(e.translation_mm, 8.0);
  EXPECT_LT(e.floor_mm, 3.2);
  // The tag's centre is the origin.
  const Eigen::Vector3d centre = *c.world_from_camera * truth.inverse() * tag_pose.translation();
  EXPECT_LT(centre.norm(), 2.0) << centre.transpose();

  // Run again on the updated file (a second calibration): one table, same result.
  r = wandrec_cli("calibrate world --camera " + q(tmp.path / "camera.toml") + " --image " +
                  q(tmp.path / "frames" / "frame_00000.png") + " --tag-size 80 --id 7");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string again = read_text(tmp.path / "camera.toml");
  EXPECT_EQ(again.find("[world_from_camera]"), again.rfind("[world_from_camera]")) << again;
  EXPECT_TRUE(load_camera_model(tmp.path / "camera.toml")
                  .world_from_camera->isApprox(*c.world_from_camera, 1e-12));
}

// The default 50 mm cube rests on the table (its -z face down, turned 40
// degrees) at (60, 80, 0); a camera 0.5 m above looks down at it. The world
// is then the table under the cube's centre, X and Y along the top tag
// (id 4 on +z: X = cube x, Y = cube y). Bounds: the multi-tag pose is better
// than a lone tag's; the same bounds hold with margin.
TEST(CalibrateWorldCli, TheCubeOnATableGivesTheTableUnderIt) {
  TempDir tmp("calibrate-world");
  const Eigen::Isometry3d truth = camera_looking_at({350, -300, 500}, {60, 80, 0});
  write_text(tmp.path / "truth.toml", camera_toml_placed(truth));
  const Eigen::Isometry3d base = pose({60, 80, 0}, rot(40, {0, 0, 1}));
  write_text(tmp.path / "cube.csv",
             trajectory_csv({0.0}, {base * pose({0, 0, 25}, rot(0, {0, 0, 1}))}));
  auto r = wandrec_cli("render --cube " + q(kCube) + " --trajectory " + q(tmp.path / "cube.csv") +
                       " --camera " + q(tmp.path / "truth.toml") + " --out " +
                       q(tmp.path / "frames") + " --noise 2 --blur 0.6 --supersample 2");
  ASSERT_EQ(r.status, 0) << r.out;
  write_text(tmp.path / "camera.toml", read_text(kCamera));
  r = wandrec_cli("calibrate world --camera " + q(tmp.path / "camera.toml") + " --frames " +
                  q(tmp.path / "frames") + " --cube " + q(kCube));
  ASSERT_EQ(r.status, 0) << r.out;
  std::cout << r.out;
  EXPECT_NE(r.out.find("top face +z (tag 4)"), std::string::npos) << r.out;
  const CameraModel c = load_camera_model(tmp.path / "camera.toml");
  ASSERT_TRUE(c.world_from_camera.has_value());
  const WorldError e = world_error(*c.world_from_camera, base.inverse() * truth, truth);
  std::cout << "[calibrate world, cube] rotation " << e.rotation_deg << " deg, translation "
            << e.translation_mm << " mm, floor points within " << e.floor_mm << " mm of z=0\n";
  EXPECT_LT(e.rotation_deg, 0.6);
  EXPECT_LT(e.translation_mm, 8.0);
  EXPECT_LT(e.floor_mm, 3.2);
}

TEST(CalibrateWorldCli, ErrorsExitWithTheirCodeAndLeaveTheFile) {
  TempDir tmp("calibrate-world");
  const std::string intrinsics = read_text(kCamera);
  write_text(tmp.path / "camera.toml", intrinsics);
  const std::string cam = " --camera " + q(tmp.path / "camera.toml");
  write_png(tmp.path / "blank.png", cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  // No tag in the frame: exit 3, naming the frame.
  auto r = wandrec_cli("calibrate world" + cam + " --image " + q(tmp.path / "blank.png") +
                       " --tag-size 80");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("no tag36h11 tag in " + (tmp.path / "blank.png").string()),
            std::string::npos)
      << r.out;
  r = wandrec_cli("calibrate world" + cam + " --image " + q(tmp.path / "blank.png") + " --cube " +
                  q(kCube));
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("no tag of the cube is seen"), std::string::npos) << r.out;
  // A tag other than the one asked for: exit 3, saying which ids it shows.
  write_text(tmp.path / "tag.csv", trajectory_csv({0.0}, {pose({0, 0, 500}, rot(20, {1, 0, 0}))}));
  r = wandrec_cli(
      "render --grid --grid-rows 1 --grid-cols 1 --grid-tag-size 80 --grid-first-id 3 "
      "--trajectory " +
      q(tmp.path / "tag.csv") + " --camera " + q(kCamera) + " --out " + q(tmp.path / "frames") +
      " --supersample 1");
  ASSERT_EQ(r.status, 0) << r.out;
  r = wandrec_cli("calibrate world" + cam + " --frames " + q(tmp.path / "frames") +
                  " --tag-size 80 --id 5");
  EXPECT_EQ(r.status, 3) << r.out;
  EXPECT_NE(r.out.find("no tag36h11 tag with id 5 in "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("(it shows id 3)"), std::string::npos) << r.out;
  // The command line: the frame twice, no tag size nor cube, both.
  r = wandrec_cli("calibrate world" + cam + " --frames " + q(tmp.path / "frames") + " --image " +
                  q(tmp.path / "blank.png") + " --tag-size 80");
  EXPECT_EQ(r.status, kExcludesError) << r.out;
  r = wandrec_cli("calibrate world" + cam + " --frames " + q(tmp.path / "frames"));
  EXPECT_EQ(r.status, kValidationError) << r.out;
  EXPECT_NE(r.out.find("give one of --tag-size MM or --cube FILE"), std::string::npos) << r.out;
  r = wandrec_cli("calibrate world" + cam + " --frames " + q(tmp.path / "frames") +
                  " --tag-size 80 --cube " + q(kCube));
  EXPECT_EQ(r.status, kExcludesError) << r.out;
  EXPECT_EQ(read_text(tmp.path / "camera.toml"), intrinsics);
  // The frame must have the camera's size.
  write_png(tmp.path / "small.png", cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  r = wandrec_cli("calibrate world" + cam + " --image " + q(tmp.path / "small.png") +
                  " --tag-size 80");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("small.png is 320x240, the camera model"), std::string::npos) << r.out;
  EXPECT_EQ(read_text(tmp.path / "camera.toml"), intrinsics);
}

}  // namespace
}  // namespace wandrec::tracker
