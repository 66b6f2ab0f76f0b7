// SPDX-License-Identifier: MIT
#include "pipeline/noise.hpp"

#include <cmath>
#include <vector>

#include "pipeline/median.hpp"

namespace wandrec::pipeline {

double estimate_noise_mm(const Samples& s) {
  if (s.size() < 4) return 0.0;
  std::vector<double> d;
  d.reserve(3 * (s.size() - 3));
  for (std::size_t i = 0; i + 3 < s.size(); ++i) {
    const Eigen::Vector3d third = s[i + 3].p - 3.0 * s[i + 2].p + 3.0 * s[i + 1].p - s[i].p;
    for (int a = 0; a < 3; ++a) d.push_back(std::abs(third[a]));
  }
  // The median absolute value of a normal variable is 0.6745 of its sigma.
  return upper_median(d) / (0.6744897501960817 * std::sqrt(20.0));
}

}  // namespace wandrec::pipeline
