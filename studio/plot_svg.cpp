// SPDX-License-Identifier: MIT
// The static SVG figure of a processed take (plot_svg.hpp).
#include "studio/plot_svg.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "common/csv_reader.hpp"
#include "pipeline/io/csv.hpp"

namespace wandrec::studio {
namespace fs = std::filesystem;

namespace {

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, std::round(v * 10) / 10);
  return std::string(buf, r.ptr);
}

// A tick step of 1, 2 or 5 times a power of ten giving about 6 ticks.
double tick_step(double span) {
  const double raw = span / 6;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (raw <= m * p) return m * p;
  }
  return 10 * p;
}

}  // namespace

PlotInput read_plot_input(const fs::path& outdir, const fs::path& input_csv) {
  PlotInput in;
  const fs::path report_path = outdir / "report.json";
  std::ifstream rf(report_path);
  if (!rf) throw std::runtime_error(report_path.string() + ": cannot be read");
  nlohmann::json report;
  try {
    report = nlohmann::json::parse(rf);
    const auto& o = report.at("origin_mm");
    in.origin = {o.at(0).get<double>(), o.at(1).get<double>(), o.at(2).get<double>()};
    in.relative = report.at("relative").get<bool>();
    for (const auto& s : report.at("sections_fitted")) {
      in.sections.push_back(
          {s.at("start").get<double>(), s.at("end").get<double>(), s.at("degree").get<int>()});
    }
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(report_path.string() + ": " + e.what());
  }
  in.input = pipeline::read_samples_csv(input_csv);
  in.optimized = pipeline::read_samples_csv(outdir / "optimized.csv");
  in.reproduced = pipeline::read_samples_csv(outdir / "reproduced.csv");
  const CsvTable kf = CsvTable::read(outdir / "keyframes.csv");
  std::array<std::size_t, 11> col{};
  const char* names[] = {"t",      "x",     "y",     "z",     "vx_out", "vy_out",
                         "vz_out", "index", "vx_in", "vy_in", "vz_in"};
  for (std::size_t c = 0; c < col.size(); ++c) col[c] = kf.require(names[c]);
  for (const CsvRow& row : kf.rows()) {
    auto num = [&](std::size_t c) { return kf.number(row, col[c]); };
    pipeline::Keyframe k;
    k.s.t = num(0);
    k.s.p = {num(1), num(2), num(3)};
    k.s.v = {num(4), num(5), num(6)};
    const Eigen::Vector3d v_in(num(8), num(9), num(10));
    if (v_in != k.s.v) k.v_in = v_in;
    const double index = num(7);
    if (!(index >= 0 && index < 1e15 && index == std::floor(index)))
      kf.fail(row, col[7], "expected a sample index, got " + csv_echo(kf.text(row, col[7])));
    k.index = static_cast<std::size_t>(index);
    in.keyframes.push_back(k);
  }
  in.title = outdir.filename().string();
  return in;
}

PlotView plot_view_from_string(const std::string& s) {
  if (s == "xy") return PlotView::XY;
  if (s == "xz") return PlotView::XZ;
  if (s == "yz") return PlotView::YZ;
  if (s == "oblique") return PlotView::Oblique;
  throw std::invalid_argument("view " + s + ": expected xy, xz, yz or oblique");
}

namespace {

// Projection onto the figure plane (u right, v up).
Eigen::Vector2d project(PlotView view, const Eigen::Vector3d& p) {
  switch (view) {
    case PlotView::XY: return {p.x(), p.y()};
    case PlotView::XZ: return {p.x(), p.z()};
    case PlotView::YZ: return {p.y(), p.z()};
    case PlotView::Oblique: break;
  }
  const double a = -0.6, e = 0.5;  // azimuth, elevation (rad)
  const double u = std::cos(a) * p.x() - std::sin(a) * p.y();
  const double d = std::sin(a) * p.x() + std::cos(a) * p.y();
  return {u, std::cos(e) * p.z() - std::sin(e) * d};
}

// The plot area of a figure and the map from the figure plane (mm) to it
// (px), fitted to every point drawn.
struct Frame {
  double width = 0, height = 0;
  double left = 64, right = 16, top = 40, bottom = 44;
  double pw = 0, ph = 0, scale = 1;
  Eigen::Vector2d mid = Eigen::Vector2d::Zero();
  double X(const Eigen::Vector2d& q) const { return left + pw / 2 + (q.x() - mid.x()) * scale; }
  double Y(const Eigen::Vector2d& q) const { return top + ph / 2 - (q.y() - mid.y()) * scale; }
};

Frame fit_frame(std::initializer_list<const std::vector<Eigen::Vector2d>*> sets, int width,
                int height) {
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
  for (const auto* set : sets) {
    for (const auto& q : *set) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  if (!(lo.x() <= hi.x())) lo = hi = Eigen::Vector2d::Zero();
  Frame f;
  f.width = width;
  f.height = height;
  f.pw = width - f.left - f.right;
  f.ph = height - f.top - f.bottom;
  const Eigen::Vector2d span = (hi - lo).cwiseMax(1e-6);
  f.scale = std::min(f.pw / span.x(), f.ph / span.y()) * 0.94;
  f.mid = (lo + hi) / 2;
  return f;
}

// The grid, tick labels and axis names (mm) of an axis-aligned view.
void write_axes(std::ostream& o, const Frame& f, PlotView view) {
  const char* names[3][2] = {{"x", "y"}, {"x", "z"}, {"y", "z"}};
  const int vi = static_cast<int>(view);
  const double ux0 = f.mid.x() - f.pw / 2 / f.scale, ux1 = f.mid.x() + f.pw / 2 / f.scale;
  const double vy0 = f.mid.y() - f.ph / 2 / f.scale, vy1 = f.mid.y() + f.ph / 2 / f.scale;
  const double su = tick_step(ux1 - ux0), sv = tick_step(vy1 - vy0);
  o << "<g stroke=\"#ddd\">\n";
  for (double u = std::ceil(ux0 / su) * su; u <= ux1; u += su)
    o << "<line x1=\"" << num(f.X({u, 0})) << "\" y1=\"" << f.top << "\" x2=\"" << num(f.X({u, 0}))
      << "\" y2=\"" << f.top + f.ph << "\"/>\n";
  for (double v = std::ceil(vy0 / sv) * sv; v <= vy1; v += sv)
    o << "<line x1=\"" << f.left << "\" y1=\"" << num(f.Y({0, v})) << "\" x2=\"" << f.left + f.pw
      << "\" y2=\"" << num(f.Y({0, v})) << "\"/>\n";
  o << "</g>\n<g fill=\"#444\">\n";
  for (double u = std::ceil(ux0 / su) * su; u <= ux1; u += su)
    o << "<text x=\"" << num(f.X({u, 0})) << "\" y=\"" << f.top + f.ph + 14
      << "\" text-anchor=\"middle\">" << num(std::abs(u) < su / 1e6 ? 0 : u) << "</text>\n";
  for (double v = std::ceil(vy0 / sv) * sv; v <= vy1; v += sv)
    o << "<text x=\"" << f.left - 4 << "\" y=\"" << num(f.Y({0, v}) + 4)
      << "\" text-anchor=\"end\">" << num(std::abs(v) < sv / 1e6 ? 0 : v) << "</text>\n";
  o << "<text x=\"" << f.left + f.pw / 2 << "\" y=\"" << f.height - 8
    << "\" text-anchor=\"middle\">" << names[vi][0] << " [mm]</text>\n"
    << "<text x=\"14\" y=\"" << f.top + f.ph / 2 << "\" transform=\"rotate(-90 14 "
    << f.top + f.ph / 2 << ")\" text-anchor=\"middle\">" << names[vi][1] << " [mm]</text>\n</g>\n";
}

void write_legend(std::ostream& o, const Frame& f, const std::string& title) {
  const struct {
    const char* color;
    const char* label;
  } legend[] = {
      {"#9a9a9a", "input"},     {"#ff9a1f", "section start"},       {"#2fbf4f", "section end"},
      {"#ff5fb4", "optimised"}, {"#e01b24", "keyframe + tangents"}, {"#5ab8f0", "reproduced"}};
  double lx = f.left;
  o << "<text x=\"" << f.left << "\" y=\"14\" font-weight=\"bold\">" << title << "</text>\n";
  for (const auto& l : legend) {
    o << "<circle cx=\"" << lx + 5 << "\" cy=\"28\" r=\"4\" fill=\"" << l.color << "\"/>"
      << "<text x=\"" << lx + 12 << "\" y=\"32\">" << l.label << "</text>\n";
    lx += 22 + 6.2 * static_cast<double>(std::string(l.label).size());
  }
}

void write_dots(std::ostream& o, const Frame& f, const std::vector<Eigen::Vector2d>& pts,
                const char* color, double r) {
  o << "<g fill=\"" << color << "\">\n";
  for (const auto& q : pts)
    o << "<circle cx=\"" << num(f.X(q)) << "\" cy=\"" << num(f.Y(q)) << "\" r=\"" << r << "\"/>\n";
  o << "</g>\n";
}

// Tangent handles: P - V_in T_in / 3, P and P + V T_out / 3 (V_in = V
// except at a velocity break).
void write_tangents(std::ostream& o, const Frame& f, PlotView view, const pipeline::Keyframes& k) {
  o << "<g fill=\"none\" stroke=\"#a01018\" stroke-width=\"1\">\n";
  for (std::size_t i = 0; i < k.size(); ++i) {
    const double tin = i > 0 ? k[i].s.t - k[i - 1].s.t : 0;
    const double tout = i + 1 < k.size() ? k[i + 1].s.t - k[i].s.t : 0;
    const Eigen::Vector2d a = project(view, k[i].s.p - pipeline::incoming_velocity(k[i]) * tin / 3);
    const Eigen::Vector2d m = project(view, k[i].s.p);
    const Eigen::Vector2d b = project(view, k[i].s.p + k[i].s.v * tout / 3);
    o << "<path d=\"M" << num(f.X(a)) << ',' << num(f.Y(a)) << " L" << num(f.X(m)) << ','
      << num(f.Y(m)) << " L" << num(f.X(b)) << ',' << num(f.Y(b)) << "\"/>\n";
  }
  o << "</g>\n";
}

// Rings at the optimised samples nearest to each section's ends; how many.
std::size_t write_section_marks(std::ostream& o, const Frame& f, PlotView view,
                                const PlotInput& in) {
  if (in.optimized.empty()) return 0;
  auto nearest = [&](double t) {
    auto it = std::lower_bound(in.optimized.begin(), in.optimized.end(), t,
                               [](const pipeline::Sample& s, double x) { return s.t < x; });
    if (it == in.optimized.end()) --it;
    if (it != in.optimized.begin() && std::abs((it - 1)->t - t) < std::abs(it->t - t)) --it;
    return project(view, it->p);
  };
  std::size_t marks = 0;
  for (const auto& s : in.sections) {
    for (const auto& [q, color] :
         {std::pair{nearest(s.start), "#ff9a1f"}, std::pair{nearest(s.end), "#2fbf4f"}}) {
      o << "<circle cx=\"" << num(f.X(q)) << "\" cy=\"" << num(f.Y(q))
        << "\" r=\"5\" fill=\"none\" stroke-width=\"2\" stroke=\"" << color << "\"/>\n";
      ++marks;
    }
  }
  return marks;
}

}  // namespace

std::string render_svg(const PlotInput& in, PlotView view, int width, int height,
                       PlotCounts* counts) {
  const Eigen::Vector3d shift = in.relative ? in.origin : Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector2d> input, optimized, reproduced, keyframes;
  for (const auto& s : in.input) input.push_back(project(view, s.p - shift));
  for (const auto& s : in.optimized) optimized.push_back(project(view, s.p));
  for (const auto& s : in.reproduced) reproduced.push_back(project(view, s.p));
  for (const auto& k : in.keyframes) keyframes.push_back(project(view, k.s.p));
  const Frame f = fit_frame({&input, &optimized, &reproduced}, width, height);

  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" viewBox=\"0 0 " << width << ' ' << height
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
  o << "<rect x=\"" << f.left << "\" y=\"" << f.top << "\" width=\"" << f.pw << "\" height=\""
    << f.ph << "\" fill=\"none\" stroke=\"#888\"/>\n";
  // No ticks for the oblique view: its axes are not the plot's.
  if (view != PlotView::Oblique) write_axes(o, f, view);
  write_legend(o, f, in.title);
  o << "<g clip-path=\"inset(0)\">\n";
  PlotCounts c;
  write_dots(o, f, input, "#9a9a9a", 1.6);
  c.input = input.size();
  o << "<polyline fill=\"none\" stroke=\"#5ab8f0\" stroke-width=\"1.6\" points=\"";
  for (const auto& q : reproduced) o << num(f.X(q)) << ',' << num(f.Y(q)) << ' ';
  o << "\"/>\n";
  c.reproduced = reproduced.size();
  write_dots(o, f, optimized, "#ff5fb4", 1.8);
  c.optimized = optimized.size();
  write_tangents(o, f, view, in.keyframes);
  write_dots(o, f, keyframes, "#e01b24", 3.6);
  c.keyframes = keyframes.size();
  c.section_marks = write_section_marks(o, f, view, in);
  o << "</g>\n</svg>\n";
  if (counts) *counts = c;
  return o.str();
}

}  // namespace wandrec::studio
