// SPDX-License-Identifier: MIT
#include "pipeline/velocity.hpp"

namespace wandrec::pipeline {

void compute_velocities(std::span<Sample> s) {
  if (s.size() < 2) {
    for (Sample& x : s) x.v.setZero();
    return;
  }
  for (std::size_t i = 0; i + 1 < s.size(); ++i) {
    s[i].v = (s[i + 1].p - s[i].p) / (s[i + 1].t - s[i].t);
  }
  s.back().v = s[s.size() - 2].v;
}

}  // namespace wandrec::pipeline
