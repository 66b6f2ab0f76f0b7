// SPDX-License-Identifier: MIT
#include "pipeline/process.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/number_format.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/keyframes.hpp"
#include "pipeline/orientation.hpp"
#include "pipeline/outliers.hpp"
#include "pipeline/velocity.hpp"

namespace wandrec::pipeline {
namespace {

// A step of more than a quarter turn between two recorded samples: sampled
// orientations cannot tell a turn from the one the other way round (at half
// a turn they are the same), so the curve, which follows the shorter way,
// may turn the wrong way there.
void warn_fast_turns(const Samples& kept, std::vector<std::string>& warnings) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  const RotationLimit limit(kMaxKeyframeRotationDeg / kDeg);
  std::size_t count = 0;
  double worst = 0.0, at = 0.0;
  for (std::size_t i = 1; i < kept.size(); ++i) {
    if (!limit.exceeded(kept[i - 1].q, kept[i].q)) continue;
    const double a = angle_between(kept[i - 1].q, kept[i].q) * kDeg;
    ++count;
    if (a > worst) {
      worst = a;
      at = kept[i].t;
    }
  }
  if (count == 0) return;
  warnings.push_back(
      "orientation turns " + format_double(std::round(worst * 10.0) / 10.0) +
      " deg between two samples at t = " + format_double(std::round(at * 1e6) / 1e6) + " s (" +
      std::to_string(count) + " steps of more than " + format_double(kMaxKeyframeRotationDeg) +
      " deg): a turn of half a turn or more between samples cannot be told from "
      "a shorter one the other way round; the curve takes the shorter way");
}

}  // namespace

Result process(const Samples& in, const Params& params) {
  validate(params);
  if (in.size() < 2) {
    throw std::invalid_argument("process: need at least 2 samples, got " +
                                std::to_string(in.size()));
  }
  Result r;
  r.start_time_s = in.front().t;
  r.input = in;
  for (std::size_t i = 0; i < r.input.size(); ++i) {
    r.input[i].t -= r.start_time_s;
    if (i > 0 && !(r.input[i].t > r.input[i - 1].t)) {
      throw std::invalid_argument("process: time does not increase at sample " + std::to_string(i));
    }
  }
  compute_velocities(r.input);

  OutlierResult o = remove_outliers(r.input, params.rd_mm_s);
  r.outlier_indices = std::move(o.removed);
  Samples kept = std::move(o.kept);
  if (r.outlier_indices.size() * 2 > r.input.size()) {
    r.warnings.push_back("outlier removal dropped " + std::to_string(r.outlier_indices.size()) +
                         " of " + std::to_string(r.input.size()) + " samples: is rd (" +
                         format_double(params.rd_mm_s) + " mm/s) below the motion's speed?");
  }

  warn_fast_turns(kept, r.warnings);
  r.optimized = kept;
  std::vector<Section> sections = params.sections;
  if (sections.empty() && params.section_length_s > 0.0) {
    sections = auto_sections(r.optimized, params.section_length_s, params.section_degree);
  }
  const SmoothingOptions opts{params.joint_continuity, params.smooth_orientation};
  if (params.breaks) r.breaks = detect_breaks(r.optimized, params);
  if (r.breaks.empty()) {
    r.sections = smooth(r.optimized, sections, opts);
  } else {
    r.sections =
        smooth_between_breaks(r.optimized, r.breaks, params.sections, params.section_length_s,
                              params.section_degree, opts, r.warnings);
  }
  for (const SectionFit& f : r.sections) {
    if (f.orientation_unsmoothed == 0) continue;
    r.warnings.push_back(
        "orientation turns too fast to smooth in section " + format_double(f.section.start) + ":" +
        format_double(f.section.end) + " (more than 120 deg within 3 sample steps); " +
        std::to_string(f.orientation_unsmoothed) + " orientations left as recorded");
  }

  r.relative = !params.world;
  r.origin = r.optimized.front().p;
  Samples kept_out = kept;  // raw kept samples in output coordinates
  if (r.relative) {
    for (Sample& s : r.optimized) s.p -= r.origin;
    for (Sample& s : kept_out) s.p -= r.origin;
  }

  r.keyframes = r.breaks.empty() ? extract_keyframes(r.optimized, params)
                                 : keyframes_between_breaks(r.optimized, r.breaks, params);

  r.reproduced.reserve(r.input.size());
  for (const Sample& s : r.input) {
    const CurvePoint c = evaluate(r.keyframes, s.t);
    r.reproduced.push_back({s.t, c.p, c.q, c.v});
  }

  Metrics& m = r.metrics;
  m.input_points = r.input.size();
  m.outliers_removed = r.outlier_indices.size();
  m.kept_points = r.optimized.size();
  m.keyframes = r.keyframes.size();
  m.compression_ratio = static_cast<double>(m.kept_points) /
                        static_cast<double>(std::max<std::size_t>(1, m.keyframes));
  m.vs_optimized = curve_error(r.keyframes, r.optimized);
  m.vs_input = curve_error(r.keyframes, kept_out);
  return r;
}

}  // namespace wandrec::pipeline
