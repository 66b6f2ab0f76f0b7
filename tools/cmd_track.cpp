// SPDX-License-Identifier: MIT
// `wandrec track`: runs the cube tracker over a frame directory (frames.csv)
// and writes the pose CSV (t,x,y,z,qw,qx,qy,qz) that `wandrec process` reads.
// Reports gaps and the per-frame reprojection error.
#include <algorithm>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>

#include "common/toml_reader.hpp"
#include "drivers/buffer_pool.hpp"
#include "drivers/luma.hpp"
#include "drivers/replay/frame_image.hpp"
#include "drivers/replay/frame_list.hpp"
#include "pipeline/io/csv.hpp"
#include "tools/command.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::tools {
namespace {

struct TrackCmd {
  std::string frames, cube, camera, out, config;
  std::optional<double> decimate;
  std::optional<int> threads;
  bool full_frame = false;
  bool stats = false;
};

void run(const TrackCmd& o) {
  const tracker::CubeModel cube = tracker::load_cube_model(o.cube);
  const tracker::CameraModel camera = tracker::load_camera_model(o.camera);
  tracker::DetectorSettings settings;
  if (!o.config.empty()) {
    const toml::table root = parse_toml_file(o.config);
    TomlReader top(root, o.config);
    if (auto t = top.table("detector")) settings = tracker::detector_settings_from_toml(*t);
  }
  if (o.decimate) settings.decimate = *o.decimate;
  if (o.threads) settings.threads = *o.threads;
  if (o.full_frame) settings.roi = false;
  const std::vector<drivers::FrameEntry> frames = drivers::read_frame_list(o.frames);
  tracker::CubeTracker tr(cube, camera, settings);
  drivers::BufferPool pool;
  pipeline::Samples out;
  std::vector<double> errors;
  std::array<std::size_t, 7> tags_hist{};
  for (const auto& f : frames) {
    const drivers::Frame im = drivers::to_luma(drivers::read_frame_image(f.file), pool);
    if (im.width != camera.width || im.height != camera.height) {
      throw CommandError("track: " + f.file.string() + " is " + std::to_string(im.width) + "x" +
                         std::to_string(im.height) + ", the camera model " + o.camera + " is " +
                         std::to_string(camera.width) + "x" + std::to_string(camera.height));
    }
    const tracker::GrayImage g{im.data.data(), im.width, im.height, im.stride};
    if (auto p = tr.track(g, f.t)) {
      out.push_back(p->sample);
      errors.push_back(p->reprojection_error_px);
      ++tags_hist[static_cast<std::size_t>(std::min(p->tags_used, 6))];
    }
  }
  pipeline::write_samples_csv(o.out, out, {true, false, false});  // t,x,y,z,qw,qx,qy,qz
  const tracker::TrackerStats st = tr.stats();
  std::cout << "track: " << st.frames << " frames, " << st.poses << " poses -> " << o.out << "\n";
  std::cout << "  tags per pose:";
  for (std::size_t k = 1; k < tags_hist.size(); ++k) {
    if (tags_hist[k] != 0) std::cout << " " << k << ":" << tags_hist[k];
  }
  std::cout << "\n";
  if (!errors.empty()) {
    std::vector<double> s = errors;
    std::sort(s.begin(), s.end());
    double mean = 0.0;
    for (double e : s) mean += e;
    mean /= static_cast<double>(s.size());
    auto pct = [&s](double q) {
      return s[std::min(s.size() - 1, static_cast<std::size_t>(q * static_cast<double>(s.size())))];
    };
    std::cout << std::fixed << std::setprecision(3) << "  reprojection error px: mean " << mean
              << ", median " << pct(0.5) << ", p95 " << pct(0.95) << ", max " << s.back() << "\n";
  }
  std::cout << "  gaps: " << st.gaps << " (" << st.frames_without_tags << " frames without tags, "
            << st.rejected_ambiguous << " ambiguous, " << st.rejected_reprojection
            << " over the reprojection limit)\n";
  for (const auto& g : tr.gaps()) {
    std::cout << std::setprecision(3) << "    t " << g.t_first << " .. " << g.t_last << " s ("
              << g.frames << " frames)\n";
  }
  if (o.stats && st.frames > 0) {
    const double per = 1e3 / static_cast<double>(st.frames);
    std::cout << std::setprecision(2) << "  ms per frame: detect " << st.detect_seconds * per
              << ", pose " << st.pose_seconds * per << ", total " << st.total_seconds * per << "\n";
    std::cout << "  searched: " << st.roi_frames << " frames in the cube's region, "
              << st.full_frames << " whole (" << st.roi_fallbacks << " fell back from the region), "
              << std::setprecision(3) << st.searched_pixels / static_cast<double>(st.frames) / 1e3
              << " kpx per frame after decimation\n";
  }
  if (out.empty())
    throw CommandError("track: no pose in any of the " + std::to_string(frames.size()) + " frames",
                       3);
}

const bool registered = register_command("track", [](CLI::App& app) {
  auto* sub = app.add_subcommand("track", "Track the marker cube in a frame directory -> pose CSV");
  auto o = std::make_shared<TrackCmd>();
  sub->add_option("--frames", o->frames, "Frame directory with frames.csv (t,file)")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--cube", o->cube, "Cube model TOML")->required()->check(CLI::ExistingFile);
  sub->add_option("--camera", o->camera, "Camera model TOML")->required()->check(CLI::ExistingFile);
  sub->add_option("--out", o->out, "Pose CSV to write (t,x,y,z,qw,qx,qy,qz; s, mm)")->required();
  sub->add_option("--config", o->config, "TOML file whose [detector] table sets the detector")
      ->check(CLI::ExistingFile);
  sub->add_option("--decimate", o->decimate, "Detector quad decimation (overrides --config)")
      ->check(CLI::Range(1.0, 8.0));
  sub->add_option("--threads", o->threads, "Detector threads (overrides --config)")
      ->check(CLI::Range(1, 64));
  sub->add_flag("--full-frame", o->full_frame,
                "Search every whole frame for tags, not the cube's predicted region");
  sub->add_flag("--stats", o->stats,
                "Print ms per frame (detect, pose, total), the frames searched whole and the "
                "pixels searched");
  sub->callback([o] { run(*o); });
});

}  // namespace
}  // namespace wandrec::tools
