// SPDX-License-Identifier: MIT
#pragma once
// Step 2 of method.md: keyframe extraction from the optimised samples.
//  - Inflections (eq. 3) by one of three readings (params.hpp):
//    Turn: the turn w_i = V_{i-1} x V_i flips, w_i . w_prev < 0;
//    VelocityChange: A_i = V_i - V_{i-1} flips, A_i . A_prev < 0;
//    Literal: (V_{i-1} . V_i)(V_i . V_{i+1}) < 0 as printed.
//    For Turn and VelocityChange, "prev" is the direction of the value at the
//    last detected flip (or the first significant one), and only values
//    above the tolerance count, so a zero exactly on a sample or a straight
//    stretch is looked past, and a turn vector that swings round gradually
//    (a planar inflection with out-of-plane noise) is still caught. The
//    keyframe goes to the middle of the near-zero run, or to the one of the
//    two samples whose value projects least on the reference.
//  - Angle rule (eq. 4): the direction has turned by more than R_K since the
//    last keyframe of any kind.
//  - Rotation rule: the orientation has turned more than
//    kMaxKeyframeRotationDeg from the last keyframe of any kind; the
//    keyframe goes to the sample before, so the rules' neighbouring
//    keyframes are never more than that apart (unless a single step between
//    samples is), every sample between them lies within that of the first,
//    and the shorter-arc slerp between them (or between keyframes the error
//    bound adds there) follows the recorded rotation.
//  - First and last samples always.
//  - Optional error bound: keyframes are added (greedily, at the worst
//    sample) until the Bezier reproduction is within `tolerance_mm` and
//    `angle_tolerance_deg` of every optimised sample; then the inflection,
//    angle and error-bound keyframes the bound does not need are dropped
//    (prune_keyframes), so with the bound on the rules above only seed the
//    search, and keyframe velocities are fitted, not the samples' own.
#include <vector>

#include "pipeline/bezier.hpp"
#include "pipeline/params.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

// Largest rotation (degrees) between neighbouring keyframes that the
// rotation rule allows: a quarter turn, half of the half turn beyond which
// slerp would go the other way round.
inline constexpr double kMaxKeyframeRotationDeg = 90.0;

// Indices of inflection samples (never the first or last sample).
std::vector<std::size_t> find_inflections(const Samples& s, InflectionTest test,
                                          double tolerance_deg);

// The whole of step 2 on samples with velocities. Needs >= 1 sample.
Keyframes extract_keyframes(const Samples& s, const Params& p);

// The error bound: largest distance (mm) and rotation angle (degrees) of the
// reproduction from any sample; 0 turns that part off.
struct ErrorBound {
  double position_mm = 0.0;
  double angle_deg = 0.0;
};

// The error of the curve at a sample as a fraction of an ErrorBound (the
// larger of position and angle; a bound of 0 is not checked).
class BoundError {
 public:
  explicit BoundError(const ErrorBound& b);
  bool active() const { return inv_p_ > 0.0 || inv_a_ > 0.0; }
  // The error when it may exceed `floor`; otherwise some value <= floor (the
  // exact angle is only worked out when its one-dot-product upper bound
  // could exceed the floor).
  double at(const CurvePoint& c, const Sample& s, double floor) const;
  // The same for the curve's position p and orientation q.
  double at(const Eigen::Vector3d& p, const Eigen::Quaterniond& q, const Sample& s,
            double floor) const;
  // Whether the angle part is checked.
  bool angular() const { return inv_a_ > 0.0; }

 private:
  double inv_p_ = 0.0, inv_a_ = 0.0;
};

// Adds ErrorBound keyframes, each at the sample worst relative to its bound,
// until every sample is within the bound of the reproduction (no-op when both
// parts are off). `k` must be sorted by index.
void refine_keyframes(const Samples& s, Keyframes& k, const ErrorBound& bound);
void refine_keyframes(const Samples& s, Keyframes& k, double tolerance_mm);

// With the bound on, drops the keyframes it does not need: in time order,
// an inflection, angle or error-bound keyframe goes when, with the leaving
// velocity of the keyframe before it and the arriving one of the keyframe
// after it refitted by least squares to the samples of the segments they
// then shape, every sample of those segments stays within the bound and
// their RMS distance within kMergeRmsFraction of the position bound (passes
// until one drops nothing). The first, the last, break and rotation
// keyframes always stay. No-op with the bound off.
void prune_keyframes(const Samples& s, Keyframes& k, const ErrorBound& bound);

// The RMS part of prune_keyframes: filled up to the bound everywhere, a
// curve through noisy samples would add most of the bound to their distance
// from the true path.
inline constexpr double kMergeRmsFraction = 0.45;

}  // namespace wandrec::pipeline
