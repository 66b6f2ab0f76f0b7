// SPDX-License-Identifier: MIT
#pragma once
// The position noise of a take, estimated from the samples alone.
//
// The third difference of evenly timed samples, x[i+3] - 3x[i+2] + 3x[i+1]
// - x[i], nearly cancels a smooth motion (what is left is x''' dt^3) and
// turns white noise of deviation sigma into noise of variance 20 sigma^2.
// The median of its absolute value, scaled for a normal distribution
// (1.4826 / sqrt(20)), is therefore an estimate of sigma that the motion
// and a few jumps barely move. All three axes are pooled.
#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

// Noise deviation per axis in mm; 0 for fewer than 4 samples.
double estimate_noise_mm(const Samples& s);

}  // namespace wandrec::pipeline
