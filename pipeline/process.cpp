// SPDX-License-Identifier: MIT
#include "pipeline/process.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>

#include "common/number_format.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/keyframes.hpp"
#include "pipeline/noise.hpp"
#include "pipeline/orientation.hpp"
#include "pipeline/outliers.hpp"
#include "pipeline/velocity.hpp"

namespace wandrec::pipeline {
namespace {

// The rotation angle between two orientations in degrees, as
// angle_between gives it: 2 asin(s), s the sine of half the angle, by its
// series where s is small (the terms left off are below 1e-17 of the sum
// for s^2 <= 2.5e-3, a turn of up to 5.7 degrees), exactly otherwise.
double angle_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  const Eigen::Quaterniond d = a.conjugate() * b;
  const double s2 = d.vec().squaredNorm() / (a.squaredNorm() * b.squaredNorm());
  if (!(s2 <= 2.5e-3)) return angle_between(a, b) * kDeg;
  // asin(s) = s sum_n (2n)! / (4^n (n!)^2 (2n + 1)) s^(2n)
  constexpr double c1 = 1.0 / 6.0, c2 = 3.0 / 40.0, c3 = 5.0 / 112.0, c4 = 35.0 / 1152.0,
                   c5 = 63.0 / 2816.0, c6 = 231.0 / 13312.0;
  const double series = 1.0 + s2 * (c1 + s2 * (c2 + s2 * (c3 + s2 * (c4 + s2 * (c5 + s2 * c6)))));
  return 2.0 * std::sqrt(s2) * series * kDeg;
}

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

// Times since the first sample. Already so (t0 = 0): kept as they are.
// Otherwise each time is taken to whole nanoseconds and subtracted in
// integers, so 1.266667 - 1 is 0.266667, not 0.26666700000000004.
void make_relative(Samples& s) {
  const double t0 = s.front().t;
  if (t0 == 0.0) return;
  constexpr double kMaxSeconds = 9.2e9;
  if (!(std::abs(t0) < kMaxSeconds) || !(std::abs(s.back().t) < kMaxSeconds)) {
    throw std::invalid_argument("process: times must lie within +-9.2e9 s");
  }
  const std::int64_t t0_ns = std::llround(t0 * 1e9);
  for (Sample& x : s) x.t = seconds_between(t0_ns, std::llround(x.t * 1e9));
}

std::string three_digits(double v) {
  std::array<char, 32> buf{};
  const auto res =
      std::to_chars(buf.data(), buf.data() + buf.size(), v, std::chars_format::general, 3);
  return std::string(buf.data(), res.ptr);
}

// The bounds that depend on the take: automatic sections span at least 2
// sample periods.
void check_against_take(const Params& p, const Samples& s) {
  if (!p.sections.empty() || p.section_length_s == 0.0) return;
  const double period = median_period(s);
  if (p.section_length_s < 2.0 * period) {
    throw ParamError("section_length", "must span at least 2 sample periods of this take (" +
                                           three_digits(2.0 * period) + " s; got " +
                                           format_double(p.section_length_s) + " s)");
  }
}

// A section whose fit stays far from its samples, compared with their own
// noise, cannot follow the motion: its degree is too low for its length.
void warn_about_fits(const std::vector<SectionFit>& fits, double noise_mm,
                     std::vector<std::string>& warnings) {
  // A 3-D residual of pure noise has RMS sqrt(3) sigma; allow 3 times that
  // and never warn below half a millimetre.
  const double limit = std::max(0.5, 3.0 * std::sqrt(3.0) * noise_mm);
  for (const SectionFit& f : fits) {
    if (!(f.rms_residual_mm > limit)) continue;
    warnings.push_back("section " + format_double(f.section.start) + ":" +
                       format_double(f.section.end) + ":" + std::to_string(f.section.degree) +
                       " stays " + three_digits(f.rms_residual_mm) +
                       " mm RMS from its samples (their noise is about " + three_digits(noise_mm) +
                       " mm): its degree is too low for its length");
  }
}

// The curve at every input time (sorted), as evaluate() gives it, walking
// the segments instead of searching each time, into r.reproduced; and, in
// the same pass, its errors at the samples outlier removal kept (all input
// samples but the sorted r.outlier_indices) against the optimised ones and
// against the kept input ones (in output coordinates, less `offset`).
void reproduce(Result& r, const Eigen::Vector3d& offset) {
  const Keyframes& k = r.keyframes;
  const Samples& in = r.input;
  const std::size_t n = in.size();
  r.reproduced.reserve(n);
  // The samples at a segment's times, evaluated together; at or outside the
  // ends each alone.
  for (std::size_t i = 0, seg = 0; i < n;) {
    const double t = in[i].t;
    if (k.size() == 1 || t <= k.front().s.t || t >= k.back().s.t) {
      const CurvePoint c = evaluate(k, t);
      r.reproduced.push_back({t, c.p, c.q, c.v});
      ++i;
      continue;
    }
    while (k[seg + 1].s.t <= t) ++seg;  // segment k[seg] -> k[seg + 1]
    std::size_t e = i + 1;
    while (e < n && in[e].t < k[seg + 1].s.t) ++e;
    SegmentCurve(k[seg], k[seg + 1])
        .append_samples_at(std::span<const Sample>(in).subspan(i, e - i), r.reproduced);
    i = e;
  }
  const std::vector<std::size_t>& skipped = r.outlier_indices;
  ErrorSum vs_optimized, vs_optimized_deg, vs_input, vs_input_deg;
  for (std::size_t i = 0, j = 0, o = 0; i < n; ++i) {
    if (o < skipped.size() && skipped[o] == i) {
      ++o;
      continue;
    }
    if (j == r.optimized.size()) continue;  // a stage that smooth_take did not make
    const Sample& s = in[i];
    const Sample& c = r.reproduced[i];
    const Sample& opt = r.optimized[j++];
    vs_optimized.add((c.p - opt.p).norm());
    vs_optimized_deg.add(angle_deg(c.q, opt.q));
    vs_input.add((c.p - (s.p - offset)).norm());
    vs_input_deg.add(angle_deg(c.q, s.q));
  }
  r.metrics.vs_optimized = {vs_optimized.stats(), vs_optimized_deg.stats()};
  r.metrics.vs_input = {vs_input.stats(), vs_input_deg.stats()};
}

}  // namespace

Result process(const Recording& in, const Params& params) {
  return finish_take(smooth_take(in, params), params);
}

Result process(const Samples& in, const Params& params) {
  return finish_take(smooth_take(in, params), params);
}

bool same_smoothing(const Params& a, const Params& b) {
  // The fields only keyframe selection and the error bound read.
  const auto smoothing_part = [](Params p) {
    const Params d;
    p.rk_deg = d.rk_deg;
    p.inflection = d.inflection;
    p.inflection_tolerance_deg = d.inflection_tolerance_deg;
    p.tolerance_mm = d.tolerance_mm;
    p.angle_tolerance_deg = d.angle_tolerance_deg;
    return p;
  };
  return smoothing_part(a) == smoothing_part(b);
}

SmoothedTake smooth_take(const Recording& in, const Params& params) {
  SmoothedTake st = smooth_take(in.samples, params);
  st.result.start_time_s = static_cast<double>(in.start_ns) / 1e9;
  return st;
}

SmoothedTake smooth_take(const Samples& in, const Params& params) {
  validate(params);
  if (in.size() < 2) {
    throw std::invalid_argument("process: need at least 2 samples, got " +
                                std::to_string(in.size()));
  }
  Result r;
  r.start_time_s = in.front().t;
  r.input = in;
  make_relative(r.input);
  for (std::size_t i = 1; i < r.input.size(); ++i) {
    if (!(r.input[i].t > r.input[i - 1].t)) {
      throw std::invalid_argument("process: time does not increase at sample " + std::to_string(i));
    }
  }
  check_against_take(params, r.input);
  compute_velocities(r.input);

  const bool paper = params.method == Method::Paper;
  const double input_noise_mm = paper ? 0.0 : estimate_noise_mm(r.input);
  OutlierResult o =
      paper ? remove_outliers(r.input, params.rd_mm_s)
            : gate_outliers(r.input, GateSettings{params.rd_mm_s, kGateAccel, input_noise_mm});
  r.outlier_indices = std::move(o.removed);
  // The kept samples, smoothed in place below (unsmoothed, they are r.input
  // without r.outlier_indices).
  r.optimized = std::move(o.kept);
  if (r.outlier_indices.size() * 2 > r.input.size()) {
    r.warnings.push_back("outlier removal dropped " + std::to_string(r.outlier_indices.size()) +
                         " of " + std::to_string(r.input.size()) + " samples: is rd (" +
                         format_double(params.rd_mm_s) + " mm/s)" +
                         (paper ? std::string() : " or an acceleration of 10 m/s^2") +
                         " below the motion's?");
  }

  warn_fast_turns(r.optimized, r.warnings);
  // The noise of the samples before smoothing (the input's when none was dropped).
  const double noise_mm =
      !paper && r.outlier_indices.empty() ? input_noise_mm : estimate_noise_mm(r.optimized);
  if (params.breaks) r.breaks = detect_breaks(r.optimized, params, noise_mm);
  std::vector<Section> sections = params.sections;
  if (sections.empty()) {
    r.section_length_s = params.section_length_s;
    if (r.section_length_s == 0.0 && params.auto_smoothing) {
      r.section_length_s = choose_section_length(r.optimized, r.breaks, params.section_degree,
                                                 params.joint_continuity)
                               .length_s;
      r.section_length_chosen = r.section_length_s > 0.0;
    }
    if (r.section_length_s > 0.0) {
      sections = auto_sections(r.optimized, r.section_length_s, params.section_degree);
    }
  }
  const SmoothingOptions opts{params.joint_continuity, params.smooth_orientation};
  if (r.breaks.empty()) {
    r.sections = smooth(r.optimized, sections, opts);
  } else {
    r.sections = smooth_between_breaks(r.optimized, r.breaks, params.sections, r.section_length_s,
                                       params.section_degree, opts, r.warnings);
  }
  warn_about_fits(r.sections, noise_mm, r.warnings);
  for (const SectionFit& f : r.sections) {
    if (f.orientation_unsmoothed == 0) continue;
    r.warnings.push_back(
        "orientation turns too fast to smooth in section " + format_double(f.section.start) + ":" +
        format_double(f.section.end) + " (more than 120 deg within 3 sample steps); " +
        std::to_string(f.orientation_unsmoothed) + " orientations left as recorded");
  }

  r.relative = !params.world;
  r.origin = r.optimized.front().p;
  if (r.relative) {
    for (Sample& s : r.optimized) s.p -= r.origin;
  }
  return {std::move(r)};
}

Result finish_take(SmoothedTake smoothed, const Params& params) {
  validate(params);
  Result r = std::move(smoothed.result);
  r.keyframes = r.breaks.empty() ? extract_keyframes(r.optimized, params)
                                 : keyframes_between_breaks(r.optimized, r.breaks, params);

  // The curve at the kept samples is the reproduction at their input
  // times; against the raw kept samples in output coordinates.
  reproduce(r, r.relative ? r.origin : Eigen::Vector3d::Zero());

  Metrics& m = r.metrics;
  m.input_points = r.input.size();
  m.outliers_removed = r.outlier_indices.size();
  m.kept_points = r.optimized.size();
  m.keyframes = r.keyframes.size();
  m.compression_ratio = static_cast<double>(m.kept_points) /
                        static_cast<double>(std::max<std::size_t>(1, m.keyframes));
  return r;
}

}  // namespace wandrec::pipeline
