// SPDX-License-Identifier: MIT
// `wandrec calibrate world`: the world frame from one frame of a tag (or of
// the wand cube) lying on the floor or a table. The origin is the tag's
// centre (the point under the cube's centre), +Z points up out of the
// surface toward the camera's side, +X along the tag's bitmap rows (to its
// right), +Y toward its top edge. The result goes into the camera TOML as
// [world_from_camera]; the rest of the file is kept as written.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/atomic_file.hpp"
#include "common/number_format.hpp"
#include "common/toml_reader.hpp"
#include "drivers/buffer_pool.hpp"
#include "drivers/luma.hpp"
#include "drivers/replay/frame_image.hpp"
#include "drivers/replay/frame_list.hpp"
#include "tools/calibrate_world.hpp"
#include "tools/command.hpp"
#include "tracker/camera_model.hpp"
#include "tracker/cube_model.hpp"
#include "tracker/cube_tracker.hpp"
#include "tracker/detector_settings.hpp"
#include "tracker/pose_convert.hpp"
#include "tracker/tag_detector.hpp"

namespace wandrec::tools {
namespace {

namespace fs = std::filesystem;

// Exit code when the frame shows no usable tag (as `wandrec track` for no pose).
constexpr int kNoTag = 3;
// Two single-tag solutions closer than this are the same answer; up to
// kMaxMeanableDeg apart their mean is taken (they straddle the truth); further
// apart the view is ambiguous (the tracker's rule, cube_tracker.cpp).
constexpr double kSameRotationDeg = 8.0;
constexpr double kMaxMeanableDeg = 20.0;
// The cube's up axis must lie this close to the expected up direction.
constexpr double kMaxUpPriorDeg = 35.0;

struct WorldCmd {
  std::string camera, image, frames, cube, family = "tag36h11";
  std::optional<double> tag_size;
  std::optional<int> id;
  double decimate = 1.0;
  bool dry_run = false;
};

double deg(double rad) {
  return rad * 180.0 / M_PI;
}

double rotation_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return deg(Eigen::AngleAxisd(a.transpose() * b).angle());
}

fs::path first_frame(const WorldCmd& o) {
  if (!o.image.empty()) return o.image;
  const fs::path dir(o.frames);
  if (fs::exists(dir / "frames.csv")) {
    const auto list = drivers::read_frame_list(dir);
    if (list.empty()) throw CommandError("calibrate world: " + o.frames + " lists no frame", 2);
    return list.front().file;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = e.path().extension().string();
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm")
      files.push_back(e.path());
  }
  if (files.empty()) throw CommandError("calibrate world: no images in " + o.frames, 2);
  return *std::min_element(files.begin(), files.end());
}

// The frame a tag lying face up defines, as tag_from_world: world X = tag x,
// Y = -tag y, Z = -tag z (the tag's z points into the surface).
Eigen::Isometry3d tag_from_world() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return T;
}

double polygon_area(const tracker::TagObservation& o) {
  double a = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    const auto& p = o.corners[k];
    const auto& q = o.corners[(k + 1) % 4];
    a += p[0] * q[1] - q[0] * p[1];
  }
  return std::abs(a) / 2.0;
}

// RMS reprojection error of a tag pose; infinite when the tag is behind the
// camera or shows its back.
double tag_error(const tracker::CameraModel& cam, const Eigen::Isometry3d& camera_from_tag,
                 const std::vector<Eigen::Vector3d>& square, const tracker::TagObservation& o) {
  const Eigen::Vector3d c = camera_from_tag.translation();
  if (c.z() <= 0.0 || c.dot(camera_from_tag.linear().col(2)) <= 0.0)
    return std::numeric_limits<double>::infinity();
  double sum = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::Vector3d pc = camera_from_tag * square[k];
    if (pc.z() <= 0.0) return std::numeric_limits<double>::infinity();
    sum += (cam.project(pc) - Eigen::Vector2d(o.corners[k][0], o.corners[k][1])).squaredNorm();
  }
  return std::sqrt(sum / 4.0);
}

struct Found {
  Eigen::Isometry3d world_from_camera = Eigen::Isometry3d::Identity();
  std::string what;  // "tag 7 (tag36h11, 80 mm)" or "cube ..., top face +z (tag 4)"
  double reprojection_px = 0.0;
};

Found from_tag(const WorldCmd& o, const tracker::CameraModel& cam, const tracker::GrayImage& g,
               const tracker::DetectorSettings& det, const std::string& frame) {
  tracker::TagDetector detector(o.family, det);
  std::vector<tracker::TagObservation> seen = detector.detect(g);
  std::vector<int> ids;
  for (const auto& t : seen) ids.push_back(t.id);
  if (o.id) {
    seen.erase(std::remove_if(seen.begin(), seen.end(),
                              [&o](const tracker::TagObservation& t) { return t.id != *o.id; }),
               seen.end());
  }
  if (seen.empty()) {
    std::string msg = "calibrate world: no " + o.family + " tag";
    if (o.id) msg += " with id " + std::to_string(*o.id);
    msg += " in " + frame;
    if (!ids.empty()) {
      msg += " (it shows id";
      for (int i : ids) msg += " " + std::to_string(i);
      msg += ")";
    }
    throw CommandError(msg, kNoTag);
  }
  // The largest tag in the image gives the most precise pose.
  const tracker::TagObservation& t = *std::max_element(
      seen.begin(), seen.end(),
      [](const auto& a, const auto& b) { return polygon_area(a) < polygon_area(b); });
  const double h = *o.tag_size / 2.0;
  const std::vector<Eigen::Vector3d> square{{-h, h, 0.0}, {h, h, 0.0}, {h, -h, 0.0}, {-h, -h, 0.0}};
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t k = 0; k < 4; ++k) {
    object.emplace_back(square[k].x(), square[k].y(), 0.0);
    image.emplace_back(t.corners[k][0], t.corners[k][1]);
  }
  const cv::Mat K = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  cv::Mat dist(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i) dist.at<double>(0, i) = cam.dist[static_cast<std::size_t>(i)];
  std::vector<cv::Mat> rvecs, tvecs;
  cv::solvePnPGeneric(object, image, K, dist, rvecs, tvecs, false, cv::SOLVEPNP_IPPE_SQUARE);
  std::vector<Eigen::Isometry3d> sol;
  std::vector<double> err;
  for (std::size_t s = 0; s < rvecs.size(); ++s) {
    sol.push_back(tracker::to_isometry(rvecs[s], tvecs[s]));
    err.push_back(tag_error(cam, sol.back(), square, t));
  }
  const std::string name = "tag " + std::to_string(t.id);
  if (sol.empty() || !std::isfinite(*std::min_element(err.begin(), err.end())))
    throw CommandError("calibrate world: " + name + ": no pose explains its corners", kNoTag);
  const std::size_t best =
      static_cast<std::size_t>(std::min_element(err.begin(), err.end()) - err.begin());
  Eigen::Isometry3d camera_from_tag = sol[best];
  double e = err[best];
  if (sol.size() == 2) {
    // Flip ambiguity of a square: both mirror solutions may fit (small or
    // far tag, nearly frontal view).
    const double separation = rotation_deg(sol[0].linear(), sol[1].linear());
    const double lo = std::min(err[0], err[1]), hi = std::max(err[0], err[1]);
    if (separation > kSameRotationDeg && !(hi > det.ambiguity_ratio * std::max(lo, 0.05))) {
      if (separation > kMaxMeanableDeg) {
        std::ostringstream msg;
        msg << std::fixed << std::setprecision(1) << "calibrate world: " << name
            << ": two orientations " << separation
            << " degrees apart fit its corners about equally; use a larger tag or bring the "
               "camera closer";
        throw CommandError(msg.str(), kNoTag);
      }
      camera_from_tag.linear() = Eigen::Quaterniond(sol[0].linear())
                                     .slerp(0.5, Eigen::Quaterniond(sol[1].linear()))
                                     .toRotationMatrix();
      camera_from_tag.translation() = 0.5 * (sol[0].translation() + sol[1].translation());
      e = tag_error(cam, camera_from_tag, square, t);
    }
  }
  if (!(e <= det.max_reprojection_px)) {
    std::ostringstream msg;
    msg << std::setprecision(3) << "calibrate world: " << name << ": its pose reprojects " << e
        << " px RMS off the corners (limit " << det.max_reprojection_px
        << " px); is --tag-size right and the camera model the one of this image?";
    throw CommandError(msg.str(), kNoTag);
  }
  Found f;
  f.world_from_camera = (camera_from_tag * tag_from_world()).inverse();
  std::ostringstream what;
  what << name << " (" << o.family << ", " << format_double(*o.tag_size) << " mm";
  if (seen.size() > 1) what << ", the largest of " << seen.size() << " seen";
  what << ")";
  f.what = what.str();
  f.reprojection_px = e;
  return f;
}

// The cube resting on one face: the top face is the one nearest the up
// direction of an upright camera looking down; the origin lies edge/2 below the cube's centre, X
// and Y follow that face's tag (or the cube's axes when it has none).
Found from_cube(const WorldCmd& o, tracker::CameraModel cam, const tracker::GrayImage& g,
                const tracker::DetectorSettings& det, const std::string& frame) {
  const tracker::CubeModel cube = tracker::load_cube_model(o.cube);
  cam.world_from_camera.reset();  // the tracker's poses in the camera frame
  tracker::CubeTracker tr(cube, cam, det);
  const auto p = tr.track(g, 0.0);
  if (!p) {
    const tracker::TrackerStats s = tr.stats();
    std::string why = s.frames_without_tags ? "no tag of the cube is seen"
                      : s.rejected_ambiguous
                          ? "a single tag is seen and its orientation is ambiguous"
                          : "no pose reprojects within the limit";
    throw CommandError("calibrate world: " + why + " in " + frame, kNoTag);
  }
  Eigen::Isometry3d camera_from_cube = Eigen::Isometry3d::Identity();
  camera_from_cube.linear() = p->sample.q.normalized().toRotationMatrix();
  camera_from_cube.translation() = p->sample.p;
  // Up as an upright camera looking down 45 degrees would see it, in the
  // camera frame: the cube axis nearest it is up for views 10..80 degrees
  // below the horizon (less the camera's roll).
  const Eigen::Vector3d prior = Eigen::Vector3d(0.0, -1.0, -1.0).normalized();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  double best = -2.0;
  for (int axis = 0; axis < 3; ++axis) {
    for (double sign : {1.0, -1.0}) {
      const Eigen::Vector3d a = sign * Eigen::Vector3d::Unit(axis);
      const double s = (camera_from_cube.linear() * a).dot(prior);
      if (s > best) {
        best = s;
        up = a;
      }
    }
  }
  if (deg(std::acos(std::clamp(best, -1.0, 1.0))) > kMaxUpPriorDeg) {
    throw CommandError(
        "calibrate world: which face of the cube is up is unclear in " + frame +
            " (the camera should look down at it, 10..80 degrees below the horizon, the image "
            "upright); or use a tag",
        kNoTag);
  }
  const tracker::CubeFace* top = nullptr;
  for (const auto& f : cube.faces) {
    if (f.normal.isApprox(up)) top = &f;
  }
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  if (top != nullptr) {
    x = top->cube_from_tag.linear().col(0);
  } else {
    for (int axis = 0; axis < 3 && x.isZero(); ++axis) {
      if (std::abs(up[axis]) < 0.5) x = Eigen::Vector3d::Unit(axis);
    }
  }
  Eigen::Isometry3d cube_from_world = Eigen::Isometry3d::Identity();
  cube_from_world.linear().col(0) = x;
  cube_from_world.linear().col(1) = up.cross(x);
  cube_from_world.linear().col(2) = up;
  cube_from_world.translation() = -up * (cube.edge_mm / 2.0);
  Found f;
  f.world_from_camera = (camera_from_cube * cube_from_world).inverse();
  const char* axes[] = {"+x", "-x", "+y", "-y", "+z", "-z"};
  int ai = 0;
  for (int k = 0; k < 6; ++k) {
    const double sign = k % 2 ? -1.0 : 1.0;
    if ((sign * Eigen::Vector3d::Unit(k / 2)).isApprox(up)) ai = k;
  }
  std::ostringstream what;
  what << "the cube " << o.cube << " (" << p->tags_used << " tags), top face " << axes[ai];
  if (top != nullptr) what << " (tag " << top->id << ")";
  f.what = what.str();
  f.reprojection_px = p->reprojection_error_px;
  return f;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") + 1 - b);
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw CommandError("calibrate world: cannot read " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::string with_world_from_camera(const std::string& text, const Eigen::Isometry3d& T,
                                   const std::string& comment) {
  std::vector<std::string> kept;
  std::istringstream lines(text);
  bool inside = false;
  for (std::string line; std::getline(lines, line);) {
    const std::string t = trim(line);
    if (!t.empty() && t[0] == '[') {
      const std::string header = t.substr(0, t.find(']') + 1);
      std::string name;
      for (char c : header) {
        if (c != '[' && c != ']' && c != ' ' && c != '\t') name += c;
      }
      inside = name == "world_from_camera";
      if (inside) continue;
    }
    if (!inside) kept.push_back(line);
  }
  while (!kept.empty() && trim(kept.back()).empty()) kept.pop_back();
  std::ostringstream os;
  for (const auto& l : kept) os << l << "\n";
  const Eigen::Vector3d p = T.translation();
  Eigen::Quaterniond q(T.linear());
  q.normalize();
  if (q.w() < 0.0) q.coeffs() *= -1.0;
  os << "\n[world_from_camera]\n";
  std::istringstream cl(comment);
  for (std::string line; std::getline(cl, line);) os << "# " << line << "\n";
  os << "position_mm = [" << format_double(p.x()) << ", " << format_double(p.y()) << ", "
     << format_double(p.z()) << "]\n";
  os << "quaternion = [" << format_double(q.w()) << ", " << format_double(q.x()) << ", "
     << format_double(q.y()) << ", " << format_double(q.z()) << "]  # w x y z\n";
  return os.str();
}

namespace {

void run(const WorldCmd& o) {
  if (o.image.empty() == o.frames.empty())
    throw CLI::ValidationError("calibrate world: give one of --image FILE or --frames DIR");
  if (o.cube.empty() == !o.tag_size)
    throw CLI::ValidationError("calibrate world: give one of --tag-size MM or --cube FILE");
  const tracker::CameraModel cam = tracker::load_camera_model(o.camera);
  const fs::path frame = first_frame(o);
  drivers::BufferPool pool;
  const drivers::Frame im = drivers::to_luma(drivers::read_frame_image(frame), pool);
  if (im.width != cam.width || im.height != cam.height) {
    throw CommandError("calibrate world: " + frame.string() + " is " + std::to_string(im.width) +
                       "x" + std::to_string(im.height) + ", the camera model " + o.camera + " is " +
                       std::to_string(cam.width) + "x" + std::to_string(cam.height));
  }
  const tracker::GrayImage g{im.data.data(), im.width, im.height, im.stride};
  tracker::DetectorSettings det;
  det.decimate = o.decimate;
  const Found f = o.cube.empty() ? from_tag(o, cam, g, det, frame.string())
                                 : from_cube(o, cam, g, det, frame.string());

  const Eigen::Isometry3d& W = f.world_from_camera;
  const Eigen::Vector3d centre = W.translation();
  const Eigen::Vector3d axis = W.linear().col(2);  // the optical axis in the world
  const double below_horizon = deg(std::asin(std::clamp(-axis.z(), -1.0, 1.0)));
  std::ostringstream comment;
  comment << "wandrec calibrate world: " << f.what << " in " << frame.filename().string();
  const std::string text = with_world_from_camera(read_text(o.camera), W, comment.str());
  // What is written must read back as this camera with this pose.
  const toml::table t = parse_toml_text(text, o.camera);
  TomlReader r(t, o.camera);
  const tracker::CameraModel back = tracker::camera_model_from_toml(r);
  if (!back.world_from_camera || !back.world_from_camera->isApprox(W, 1e-9) || back.fx != cam.fx ||
      back.width != cam.width)
    throw CommandError("calibrate world: " + o.camera +
                       " holds [world_from_camera] in a form this command cannot replace (a "
                       "dotted or inline key?); remove it and run again");
  if (!o.dry_run) write_file_atomic(o.camera, text);
  std::cout << std::fixed << std::setprecision(1) << "calibrate world: " << f.what
            << ", reprojection " << std::setprecision(2) << f.reprojection_px << " px RMS\n"
            << std::setprecision(1) << "  camera centre in the world: " << centre.x() << ", "
            << centre.y() << ", " << centre.z() << " mm (height " << centre.z() << " mm), looking "
            << below_horizon << " degrees below the horizon\n"
            << "  world: origin at the "
            << (o.cube.empty() ? "tag's centre" : "centre of the cube's bottom face")
            << ", +Z up, mm\n"
            << (o.dry_run ? "  (dry run: " + o.camera + " unchanged)\n"
                          : "  -> [world_from_camera] in " + o.camera + "\n");
}

}  // namespace

void add_calibrate_world(CLI::App& calibrate) {
  auto* sub = calibrate.add_subcommand(
      "world",
      "World frame from one frame of a tag (or the cube) lying on the floor or a table: origin at "
      "its centre, +Z up, x along the tag; writes [world_from_camera] into the camera TOML");
  auto o = std::make_shared<WorldCmd>();
  sub->add_option("--camera", o->camera,
                  "Camera TOML; its [world_from_camera] is replaced, the rest kept")
      ->required()
      ->check(CLI::ExistingFile);
  auto* image =
      sub->add_option("--image", o->image, "The frame, an image file")->check(CLI::ExistingFile);
  sub->add_option(
         "--frames", o->frames,
         "Or a frame directory: its first frame (frames.csv, else its first image by name)")
      ->check(CLI::ExistingDirectory)
      ->excludes(image);
  auto* size = sub->add_option("--tag-size", o->tag_size, "Edge of the tag's black square, mm")
                   ->check(CLI::PositiveNumber);
  auto* family = sub->add_option("--family", o->family, "Tag family (default tag36h11)");
  auto* id = sub->add_option("--id", o->id, "Use the tag with this id (default: the largest seen)")
                 ->check(CLI::NonNegativeNumber);
  sub->add_option("--cube", o->cube,
                  "Instead of a tag: the wand cube (cube TOML) resting on a face; the origin is "
                  "under its centre")
      ->check(CLI::ExistingFile)
      ->excludes(size)
      ->excludes(family)
      ->excludes(id);
  sub->add_option("--decimate", o->decimate, "Detector quad decimation (default 1)")
      ->check(CLI::Range(1.0, 8.0));
  sub->add_flag("--dry-run", o->dry_run, "Print the result without writing the camera file");
  sub->callback([o] { run(*o); });
}

}  // namespace wandrec::tools
