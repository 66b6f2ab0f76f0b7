// SPDX-License-Identifier: MIT
#include "pipeline/outliers.hpp"

namespace wandrec::pipeline {

OutlierResult remove_outliers(const Samples& input, double rd_mm_s) {
  OutlierResult r;
  r.kept.reserve(input.size());
  for (std::size_t i = 0; i < input.size(); ++i) {
    if (!r.kept.empty()) {
      const Sample& last = r.kept.back();
      if ((input[i].p - last.p).norm() > rd_mm_s * (input[i].t - last.t)) {
        r.removed.push_back(i);
        continue;
      }
    }
    r.kept.push_back(input[i]);
  }
  return r;
}

}  // namespace wandrec::pipeline
