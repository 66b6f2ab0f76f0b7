// SPDX-License-Identifier: MIT
#pragma once
// Orientation smoothing through any number of turns.
//
// A rotation vector w = log(q_c^-1 q) is a faithful chart of the
// orientations near q_c only while they stay well within 180 degrees of it,
// so a whole smoothing chain (which may spin several turns) cannot share one
// chart. Instead each smoothing section is cut into orientation pieces whose
// samples all stay within `kChartSpanDeg` of the piece's own centre
// orientation (halving a piece until they do), each piece is fitted by least
// squares in its own chart (the Legendre least squares of the position
// fit), and neighbouring pieces of a chain overlap: over a quarter of the
// shorter piece on each side of their joint both fits are evaluated and
// blended with a C2 weight (6x^5 - 15x^4 + 10x^3), by normalised linear
// interpolation along the shorter arc (the two fits agree to well under a
// degree there, where it follows slerp's path). The result is
// smooth wherever the fits are, unit by construction, and right whatever
// the total turn. A piece that cannot be halved any more (fewer than 8
// samples) and still turns more than 120 degrees from its middle sample (40
// degrees or more per sample step) is left as recorded and counted.
#include <cstddef>
#include <span>
#include <vector>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

// Largest angle (degrees) between a piece's centre and any of its samples.
inline constexpr double kChartSpanDeg = 90.0;

// One smoothing section as fitted for positions: samples [first, first + count)
// with the section's degree; `joined` says it is joined to the next span.
struct OrientationSpan {
  std::size_t first = 0;
  std::size_t count = 0;
  int degree = 3;
  bool joined = false;
};

struct OrientationSmoothing {
  std::size_t pieces = 0;               // charts used
  std::vector<std::size_t> unsmoothed;  // per span: samples left as recorded (turning too fast)
  double max_chart_deg = 0.0;           // largest angle of a sample from its chart centre
};

// Smooths s[i].q for the samples of `spans` (sorted, not overlapping).
OrientationSmoothing smooth_orientations(Samples& s, std::span<const OrientationSpan> spans);

}  // namespace wandrec::pipeline
