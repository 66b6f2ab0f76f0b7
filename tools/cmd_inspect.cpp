// SPDX-License-Identifier: MIT
// `wandrec inspect FILE [--at T]...`: reads an emitted motion file (.mrs,
// .json, .gltf, .glb, .bvh; emit/reader.hpp), validates it and prints its
// summary and, for each --at, the pose at that time in the recording frame.
// The output is "key: value" lines (docs/emitters.md, "Reading the files
// back"); every number is the shortest text that reads back to the same
// double.
#include <charconv>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/number_format.hpp"
#include "emit/reader.hpp"
#include "tools/command.hpp"

namespace wandrec::tools {
namespace {

struct InspectOptions {
  std::string file;
  std::vector<std::string> at;
  std::optional<std::string> frame;
};

std::string vec(const Eigen::Vector3d& v) {
  return format_double(v.x()) + " " + format_double(v.y()) + " " + format_double(v.z());
}

double parse_time(const std::string& s) {
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v))
    throw CommandError("inspect: --at: expected a finite time in seconds, got '" + s + "'", 2);
  return v;
}

void run(const InspectOptions& o) {
  std::vector<double> times;
  for (const std::string& s : o.at) times.push_back(parse_time(s));
  std::optional<emit::Frame> flag_frame;
  if (o.frame) {
    try {
      flag_frame = emit::parse_frame(*o.frame);
    } catch (const std::invalid_argument& e) {
      throw CommandError(std::string("inspect: --frame: ") + e.what(), 2);
    }
  }
  emit::Motion m;
  try {
    m = emit::read_motion_file(o.file);
  } catch (const InputError& e) {
    throw CommandError(e.what(), 2);
  }
  if (flag_frame && m.frame && *flag_frame != *m.frame)
    throw CommandError("inspect: --frame " + *o.frame + ": " + o.file + " states the " +
                           emit::to_string(*m.frame) + " frame",
                       2);
  const emit::Frame frame = emit::recording_frame(m, flag_frame.value_or(emit::Frame::Camera));
  const Eigen::AlignedBox3d box = emit::position_bounds(m, frame);
  std::cout << "file: " << o.file << "\n"
            << "format: " << emit::to_string(m.format) << "\n"
            << "name: " << m.name << "\n"
            << "frame: " << emit::to_string(frame)
            << (m.frame ? " (stated in the file)" : " (not stated in the file; --frame)") << "\n"
            << "axes: " << m.axes << "\n"
            << "units: " << m.units << "\n"
            << "interpolation: " << m.interpolation << "\n"
            << (m.sampled ? "samples: " : "keyframes: ") << m.count << "\n"
            << "start_s: " << format_double(m.t_first) << "\n"
            << "end_s: " << format_double(m.t_last) << "\n"
            << "duration_s: " << format_double(m.t_last - m.t_first) << "\n"
            << "bounds_min_mm: " << vec(box.min()) << "\n"
            << "bounds_max_mm: " << vec(box.max()) << "\n";
  for (const double t : times) {
    const emit::MotionPose p = emit::pose_at(m, t, frame);
    const Eigen::Quaterniond& q = p.orientation;
    std::cout << "at_s: " << format_double(t) << "\n"
              << "position_mm: " << vec(p.position_mm) << "\n"
              << "orientation_wxyz: " << format_double(q.w()) << " " << format_double(q.x()) << " "
              << format_double(q.y()) << " " << format_double(q.z()) << "\n";
  }
}

const bool registered = register_command("inspect", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "inspect",
      "validate an emitted motion file (.mrs, .json, .gltf, .glb, .bvh) and print its summary "
      "and poses");
  auto o = std::make_shared<InspectOptions>();
  sub->add_option("FILE", o->file, "the file; its extension names the format")->required();
  sub->add_option("--at", o->at,
                  "print the pose at this method time in s (the t of reproduced.csv; BVH: s "
                  "since the first frame); repeatable")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  sub->add_option("--frame", o->frame,
                  "recording frame, camera (default) or world, for files that do not state it: "
                  "converts BVH and glTF (+Y up, metres) back to mm");
  sub->callback([o] { run(*o); });
});

}  // namespace
}  // namespace wandrec::tools
