// SPDX-License-Identifier: MIT
#pragma once
// The whole method of method.md in one call (the files of a result are
// pipeline/io's):
//   input -> velocity -> outlier removal -> velocity breaks -> smoothing
//   (in pieces between breaks) -> origin -> keyframes
//   (-> error bound) -> reproduction -> metrics.
//
// Coordinates and times in a Result:
//  - every time is relative to the first input sample (start_time_s holds
//    the original first time);
//  - `input` keeps the positions as given (world, mm);
//  - `optimized`, `keyframes` and `reproduced` are in output coordinates:
//    relative to `origin` (the first optimised sample's world position)
//    unless Params::world, in which case they are world coordinates and
//    `relative` is false. Orientations are never made relative.
// A Result owns all its data; process() is a pure function (thread-safe).
#include <string>
#include <vector>

#include "pipeline/discontinuities.hpp"
#include "pipeline/metrics.hpp"
#include "pipeline/params.hpp"
#include "pipeline/sample.hpp"
#include "pipeline/smoothing.hpp"

namespace wandrec::pipeline {

struct Metrics {
  std::size_t input_points = 0;
  std::size_t outliers_removed = 0;
  std::size_t kept_points = 0;
  std::size_t keyframes = 0;
  double compression_ratio = 0.0;  // kept_points / keyframes
  CurveError vs_optimized;         // curve vs optimised samples
  CurveError vs_input;             // curve vs the kept (raw) input samples
};

struct Result {
  Samples input;
  std::vector<std::size_t> outlier_indices;  // into `input`
  Samples optimized;
  Keyframes keyframes;
  Samples reproduced;  // the curve at every input time (velocity = curve derivative)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  bool relative = true;
  double start_time_s = 0.0;
  std::vector<SectionFit> sections;  // the smoothing sections as fitted
  // The length of the automatic sections (given, or chosen from the data;
  // 0 when the user's sections or none were used), and whether it was chosen.
  double section_length_s = 0.0;
  bool section_length_chosen = false;
  std::vector<Break> breaks;  // velocity breaks, indices into `optimized`
  Metrics metrics;
  std::vector<std::string> warnings;
};

// Throws ParamError for a parameter out of bounds (for this take), and
// std::invalid_argument for bad input (fewer than 2 samples, non-increasing
// time, unusable sections).
Result process(const Samples& input, const Params& params);
// The same on a recording whose times already start at 0; start_time_s is
// its start.
Result process(const Recording& input, const Params& params);

// process() in two stages, for a caller that runs a take again with only
// the keyframe parameters changed (R_K, the inflection test, the position
// and angle bounds), as the studio's sliders do: smooth_take runs the chain
// up to the optimised samples (a Result without keyframes, reproduction or
// metrics); finish_take adds those (pass it a copy to keep the stage for the
// next run).
// finish_take(smooth_take(in, a), b) == process(in, b) whenever
// same_smoothing(a, b). Both throw as process() does.
struct SmoothedTake {
  Result result;
};
SmoothedTake smooth_take(const Samples& input, const Params& params);
SmoothedTake smooth_take(const Recording& input, const Params& params);
Result finish_take(SmoothedTake smoothed, const Params& params);
// a and b differ at most in the parameters finish_take alone reads.
bool same_smoothing(const Params& a, const Params& b);

}  // namespace wandrec::pipeline
