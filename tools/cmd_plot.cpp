// SPDX-License-Identifier: MIT
// `wandrec plot`: a processed take's five layers as an SVG figure
// (studio/plot_svg.hpp).
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "common/atomic_file.hpp"
#include "studio/plot_svg.hpp"
#include "tools/command.hpp"

namespace wandrec::tools {
namespace {
namespace fs = std::filesystem;

struct PlotOptions {
  std::string outdir;
  std::string out;
  std::string in;
  std::string view = "xy";
  std::string title;
  int width = 800;
  int height = 560;
};

void run(const PlotOptions& o) {
  studio::PlotView view;
  try {
    view = studio::plot_view_from_string(o.view);
  } catch (const std::invalid_argument& e) {
    throw CommandError(std::string("plot: ") + e.what(), 2);
  }
  if (o.width < 100 || o.height < 100 || o.width > 10000 || o.height > 10000)
    throw CommandError("plot: --width and --height must be 100..10000", 2);
  fs::path input = o.in;
  if (input.empty()) {
    for (const fs::path& p :
         {fs::path(o.outdir) / "samples.csv", fs::path(o.outdir) / ".." / "samples.csv"}) {
      if (fs::is_regular_file(p)) {
        input = p;
        break;
      }
    }
    if (input.empty())
      throw CommandError("plot: no samples.csv in or above " + o.outdir + "; give --in", 2);
  }
  studio::PlotInput pi = studio::read_plot_input(o.outdir, input);
  if (!o.title.empty()) pi.title = o.title;
  studio::PlotCounts c;
  write_file_atomic(o.out, studio::render_svg(pi, view, o.width, o.height, &c));
  std::cout << "wrote " << o.out << ": " << c.input << " input points, " << c.section_marks
            << " section marks, " << c.optimized << " optimised points, " << c.keyframes
            << " keyframes, " << c.reproduced << " curve points\n";
}

const bool registered = register_command("plot", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "plot", "draw a processed take (input, sections, optimised, keyframes, curve) as SVG");
  auto o = std::make_shared<PlotOptions>();
  sub->add_option("OUTDIR", o->outdir,
                  "directory with report.json, optimized.csv, keyframes.csv, reproduced.csv")
      ->required();
  sub->add_option("--out", o->out, "SVG file to write")->required();
  sub->add_option("--in", o->in,
                  "the raw samples CSV (default: samples.csv in OUTDIR or its parent)");
  sub->add_option("--view", o->view, "projection: xy (default), xz, yz or oblique");
  sub->add_option("--title", o->title, "title (default: the directory's name)");
  sub->add_option("--width", o->width, "width in px (default 800)");
  sub->add_option("--height", o->height, "height in px (default 560)");
  sub->callback([o] { run(*o); });
});

}  // namespace
}  // namespace wandrec::tools
