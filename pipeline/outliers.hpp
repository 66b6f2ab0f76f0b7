// SPDX-License-Identifier: MIT
#pragma once
// Step 1 (A) of method.md: outlier removal by speed (eq. 2 with R_D in mm/s).
// A sample is dropped when its distance from the last *kept* sample exceeds
// R_D times the time elapsed since that sample. The first sample is always
// kept (it anchors the test).
#include <vector>

#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

struct OutlierResult {
  Samples kept;                      // the accepted samples, in order
  std::vector<std::size_t> removed;  // indices into the input of the dropped ones
};

OutlierResult remove_outliers(const Samples& input, double rd_mm_s);

}  // namespace wandrec::pipeline
