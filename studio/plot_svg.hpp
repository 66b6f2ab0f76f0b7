// SPDX-License-Identifier: MIT
#pragma once
// `wandrec plot`: the studio's five layers of a processed take as a static
// SVG figure for reports and docs: input points grey, section start/end
// marks orange/green, optimised points pink, keyframes red with both
// tangent handles, the reproduced curve light blue; projected onto a plane
// (xy, xz, yz) or an oblique view. Pure rendering plus the file reading
// that gathers its input; no other I/O.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/params.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::studio {

struct PlotInput {
  pipeline::Samples input;      // raw samples (world)
  pipeline::Samples optimized;  // output coordinates, as the files hold them
  pipeline::Keyframes keyframes;
  pipeline::Samples reproduced;
  std::vector<pipeline::Section> sections;  // as fitted
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  bool relative = true;
  std::string title;
};

// Reads OUTDIR/{report.json, optimized.csv, keyframes.csv, reproduced.csv}
// (as `wandrec process`, the daemon and the studio's export write them) and
// the raw samples `input_csv`. Throws std::runtime_error naming the file.
PlotInput read_plot_input(const std::filesystem::path& outdir,
                          const std::filesystem::path& input_csv);

enum class PlotView { XY, XZ, YZ, Oblique };
// "xy", "xz", "yz", "oblique"; throws std::invalid_argument.
PlotView plot_view_from_string(const std::string& s);

struct PlotCounts {
  std::size_t input = 0, section_marks = 0, optimized = 0, keyframes = 0, reproduced = 0;
};

// The SVG document (width x height px); `counts` (optional) receives how
// many elements of each layer were drawn.
std::string render_svg(const PlotInput& in, PlotView view, int width, int height,
                       PlotCounts* counts = nullptr);

}  // namespace wandrec::studio
