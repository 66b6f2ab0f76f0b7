// SPDX-License-Identifier: MIT
#pragma once
// Step 0 of method.md: velocity per eq. 1 divided by the time step,
// V_i = (P_{i+1} - P_i) / (t_{i+1} - t_i) in mm/s; the last sample takes its
// predecessor's velocity. A single sample gets zero velocity.
#include <span>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

// Overwrites s[i].v for every i. Times must strictly increase.
void compute_velocities(std::span<Sample> s);

}  // namespace wandrec::pipeline
