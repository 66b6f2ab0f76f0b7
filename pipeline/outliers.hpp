// SPDX-License-Identifier: MIT
#pragma once
// Step 1 (A) of method.md: outlier removal, by one of two tests.
//
// remove_outliers (Method::Paper): eq. 2 with R_D in mm/s. A sample is
// dropped when its distance from the last *kept* sample exceeds R_D times
// the time elapsed since that sample. The first sample is always kept (it
// anchors the test).
//
// gate_outliers (Method::Auto): a two-sided extrapolation gate that keeps
// real hand motion whole and removes jumps. Each sample is predicted by
// linear extrapolation from the two samples before it that a forward pass
// trusts, and from the two after it that a backward pass trusts; it is an
// outlier only when it misses both predictions by more than
//   1/2 A |step| (|step| + |base|) + 5 sigma sqrt(3 (1 + (1+r)^2 + r^2))
// (A the acceleration allowed, step the time to the predicted sample, base
// the spacing of the two predicting samples, r = step/base, sigma the
// noise of noise.hpp): the first term is exactly how far a constant
// acceleration A bends the path away from the line, the second five
// standard deviations of the prediction's and the sample's noise in 3-D.
// Once a pass trusts a run of more than 6 samples it also applies the speed
// rule: no farther from the last trusted sample than speed * time (+ 5
// sigma sqrt(6)). A pass that meets more than 6 rejected samples in a row
// that agree among themselves trusts them instead (it had started on a
// jump, or the motion broke: a bounce), so a wrong first sample or a break
// never makes the rest of a take look wrong. Jumps of up to 6 samples are
// removed; a jump that lasts longer is taken as motion. A sample the
// passes cannot judge (a take of 3 samples) is kept.
#include <vector>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

struct OutlierResult {
  Samples kept;                      // the accepted samples, in order
  std::vector<std::size_t> removed;  // indices into the input of the dropped ones
};

OutlierResult remove_outliers(const Samples& input, double rd_mm_s);

// The acceleration of real motion the default method's gate allows, mm/s^2.
inline constexpr double kGateAccel = 10000.0;

struct GateSettings {
  double speed_mm_s = 3000.0;       // speed rule against the last trusted sample
  double accel_mm_s2 = kGateAccel;  // acceleration of real motion allowed
  double noise_mm = 0.0;            // position noise per axis (estimate_noise_mm)
};

OutlierResult gate_outliers(const Samples& input, const GateSettings& g);

}  // namespace wandrec::pipeline
