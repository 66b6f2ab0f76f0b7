// SPDX-License-Identifier: MIT
// `wandrec calibrate`: camera intrinsics from frames of an AprilTag grid
// (OpenCV calibrateCamera); writes the camera TOML and reports the
// reprojection error.
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "common/atomic_file.hpp"
#include "drivers/buffer_pool.hpp"
#include "drivers/luma.hpp"
#include "drivers/replay/frame_image.hpp"
#include "drivers/replay/frame_list.hpp"
#include "tools/calibrate_world.hpp"
#include "tools/command.hpp"
#include "tracker/calibration.hpp"

namespace wandrec::tools {
namespace {

struct CalibrateCmd {
  std::string frames, out;
  tracker::GridTarget target;
  tracker::CalibrationOptions opt;
  bool k3 = false;
  double decimate = 1.0;
};

void run(const CalibrateCmd& o) {
  // --frames and --out are required unless the `world` subcommand runs.
  if (o.frames.empty()) throw CLI::RequiredError("--frames");
  if (o.out.empty()) throw CLI::RequiredError("--out");
  std::vector<std::filesystem::path> files;
  const std::filesystem::path dir(o.frames);
  if (std::filesystem::exists(dir / "frames.csv")) {
    for (const auto& f : drivers::read_frame_list(dir)) files.push_back(f.file);
  } else {
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
      const std::string ext = e.path().extension().string();
      if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm")
        files.push_back(e.path());
    }
    std::sort(files.begin(), files.end());
  }
  if (files.empty()) throw CommandError("calibrate: no images in " + o.frames, 2);
  std::vector<cv::Mat> images;
  drivers::BufferPool pool;
  for (const auto& f : files) {
    const drivers::Frame g = drivers::to_luma(drivers::read_frame_image(f), pool);
    images.push_back(cv::Mat(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(g.data.data()),
                             static_cast<std::size_t>(g.stride))
                         .clone());
  }
  tracker::DetectorSettings det;
  det.decimate = o.decimate;
  tracker::CalibrationOptions opt = o.opt;
  opt.fix_k3 = !o.k3;
  const tracker::CalibrationResult r = tracker::calibrate_from_grid(images, o.target, det, opt);
  std::ostringstream comment;
  comment << std::setprecision(4) << "wandrec calibrate: " << r.used_views.size() << " of "
          << images.size() << " views, " << r.corners << " corners, RMS reprojection error "
          << r.rms_px << " px\ngrid " << o.target.rows << "x" << o.target.cols << " "
          << o.target.family << ", tag " << o.target.tag_size_mm << " mm, gap " << o.target.gap_mm
          << " mm";
  write_file_atomic(o.out, tracker::camera_model_to_toml(r.camera, comment.str()));
  std::cout << std::fixed << std::setprecision(3) << "calibrate: " << r.used_views.size() << " of "
            << images.size() << " views used, " << r.corners << " corners\n"
            << "  fx " << r.camera.fx << " fy " << r.camera.fy << " cx " << r.camera.cx << " cy "
            << r.camera.cy << "\n  distortion";
  for (double d : r.camera.dist) std::cout << " " << std::setprecision(5) << d;
  std::cout << std::setprecision(3) << "\n  RMS reprojection error " << r.rms_px
            << " px (worst view ";
  std::cout << (r.view_rms_px.empty()
                    ? 0.0
                    : *std::max_element(r.view_rms_px.begin(), r.view_rms_px.end()))
            << " px)\n  -> " << o.out << "\n";
}

const bool registered = register_command("calibrate", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "calibrate",
      "Camera intrinsics from frames of an AprilTag grid -> camera TOML (`calibrate world`: the "
      "world frame)");
  auto o = std::make_shared<CalibrateCmd>();
  sub->add_option("--frames", o->frames,
                  "Directory with frames.csv, or else its .png/.jpg/.pgm images (sorted by name; "
                  "required)")
      ->check(CLI::ExistingDirectory);
  sub->add_option("--out", o->out, "Camera TOML to write (required)");
  sub->add_option("--family", o->target.family, "Grid tag family (default tag36h11)");
  sub->add_option("--rows", o->target.rows, "Grid rows (default 4)")->check(CLI::Range(1, 50));
  sub->add_option("--cols", o->target.cols, "Grid columns (default 5)")->check(CLI::Range(1, 50));
  sub->add_option("--tag-size", o->target.tag_size_mm, "Tag black square, mm (default 30)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--gap", o->target.gap_mm, "Gap between tags, mm (default 10)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--first-id", o->target.first_id, "Id of the first (top-left) tag (default 0)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--min-tags", o->opt.min_tags_per_view,
                  "Views with fewer grid tags are skipped (default 4)")
      ->check(CLI::Range(1, 2500));
  sub->add_flag("--k3", o->k3, "Also estimate k3 (default: k1 k2 p1 p2 only)");
  sub->add_flag("--zero-tangential", o->opt.zero_tangential, "Fix p1 = p2 = 0");
  sub->add_option("--decimate", o->decimate, "Detector quad decimation (default 1)")
      ->check(CLI::Range(1.0, 8.0));
  sub->require_subcommand(0, 1);
  add_calibrate_world(*sub);
  sub->callback([o, sub] {
    if (sub->get_subcommands().empty()) run(*o);
  });
});

}  // namespace
}  // namespace wandrec::tools
