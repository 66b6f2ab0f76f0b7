// SPDX-License-Identifier: MIT
// `wandrec render`: draws the marker cube (or a calibration grid) at every
// pose of a trajectory CSV through a camera model and writes PNG frames plus
// frames.csv — ground truth for `wandrec track`, tests and replay data.
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>

#include "drivers/replay/frame_list.hpp"
#include "pipeline/io/csv.hpp"
#include "tools/command.hpp"
#include "tracker/camera_model.hpp"
#include "tracker/cube_model.hpp"
#include "tracker/frame_set.hpp"
#include "tracker/renderer.hpp"

namespace wandrec::tools {
namespace {

struct RenderCmd {
  std::string trajectory, cube, camera, out;
  double noise = 0.0, grain = 0.0, blur = 0.0, lighting = 0.0, lighting_period = 4.0;
  int supersample = 3;
  std::uint64_t seed = 1;
  bool grid = false;
  tracker::GridTarget target;
};

void run(const RenderCmd& o) {
  const pipeline::Samples poses = pipeline::read_samples_csv(o.trajectory);
  const tracker::CameraModel camera = tracker::load_camera_model(o.camera);
  std::unique_ptr<tracker::Renderer> renderer;
  if (!o.grid) {
    if (o.cube.empty()) throw CommandError("render: --cube is required (or use --grid)", 2);
    renderer = std::make_unique<tracker::Renderer>(tracker::load_cube_model(o.cube), camera);
  }
  std::filesystem::create_directories(o.out);
  std::vector<drivers::FrameEntry> frames;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const pipeline::Sample& s = poses[i];
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = s.q.normalized().toRotationMatrix();
    pose.translation() = s.p;
    if (camera.world_from_camera) pose = camera.world_from_camera->inverse() * pose;
    tracker::RenderOptions ro;
    ro.noise_sigma = o.noise;
    ro.noise_grain_px = o.grain;
    ro.blur_sigma = o.blur;
    ro.supersample = o.supersample;
    ro.seed = o.seed * 1000003u + i;
    ro.gain = 1.0 + o.lighting * std::sin(2.0 * M_PI * s.t / o.lighting_period);
    const cv::Mat im =
        o.grid ? tracker::render_grid(o.target, camera, pose, ro) : renderer->render(pose, ro);
    std::ostringstream name;
    name << "frame_" << std::setw(5) << std::setfill('0') << i << ".png";
    tracker::write_png(std::filesystem::path(o.out) / name.str(), im);
    frames.push_back({s.t, name.str()});
  }
  drivers::write_frame_list(o.out, frames);
  std::cout << "render: " << frames.size() << " frames " << camera.width << "x" << camera.height
            << " -> " << o.out << "/frames.csv\n";
}

const bool registered = register_command("render", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "render", "Render the marker cube (or a calibration grid) along a trajectory to PNG frames");
  auto o = std::make_shared<RenderCmd>();
  sub->add_option(
         "--trajectory", o->trajectory,
         "Pose CSV (pipeline/io/csv.hpp): t,x,y,z + qw,qx,qy,qz or rx,ry,rz (Euler, rad); s, "
         "mm; pose of the cube in "
         "the camera frame, or in the world frame when the camera has world_from_camera")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--cube", o->cube, "Cube model TOML (e.g. config/cube-50mm.toml)");
  sub->add_option("--camera", o->camera, "Camera model TOML (e.g. config/camera-640x480.toml)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", o->out, "Output directory (frame_NNNNN.png + frames.csv)")->required();
  sub->add_option("--noise", o->noise, "Gaussian sensor noise sigma, grey levels (default 0)")
      ->check(CLI::Range(0.0, 100.0));
  sub->add_option("--grain", o->grain,
                  "Spatial correlation of the noise (Gaussian sigma, px; default 0 = white); "
                  "--noise stays the final standard deviation")
      ->check(CLI::Range(0.0, 10.0));
  sub->add_option("--blur", o->blur, "Gaussian blur sigma, pixels (default 0)")
      ->check(CLI::Range(0.0, 20.0));
  sub->add_option(
         "--lighting", o->lighting,
         "Lighting change: relative brightness amplitude, sinusoidal over time (default 0)")
      ->check(CLI::Range(0.0, 0.9));
  sub->add_option("--lighting-period", o->lighting_period,
                  "Period of the lighting change, s (default 4)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--supersample", o->supersample, "Rays per pixel per axis (default 3)")
      ->check(CLI::Range(1, 8));
  sub->add_option("--seed", o->seed, "Noise seed; frame i uses seed*1000003+i (default 1)");
  sub->add_flag("--grid", o->grid, "Render an AprilTag calibration grid instead of the cube");
  sub->add_option("--grid-family", o->target.family, "Grid tag family (default tag36h11)");
  sub->add_option("--grid-rows", o->target.rows, "Grid rows (default 4)")->check(CLI::Range(1, 50));
  sub->add_option("--grid-cols", o->target.cols, "Grid columns (default 5)")
      ->check(CLI::Range(1, 50));
  sub->add_option("--grid-tag-size", o->target.tag_size_mm,
                  "Grid tag black square, mm (default 30)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--grid-gap", o->target.gap_mm, "Gap between grid tags, mm (default 10)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--grid-first-id", o->target.first_id, "Id of the first grid tag (default 0)")
      ->check(CLI::NonNegativeNumber);
  sub->callback([o] { run(*o); });
});

}  // namespace
}  // namespace wandrec::tools
