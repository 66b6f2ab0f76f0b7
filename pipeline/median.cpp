// SPDX-License-Identifier: MIT
#include "pipeline/median.hpp"

#include <algorithm>
#include <bit>
#include <cstdint>

namespace wandrec::pipeline {

// The bit patterns of non-negative doubles are in the order of their values,
// so the top 16 bits (exponent and the first 4 mantissa bits: 16 bins an
// octave) place every value in a bin of ascending ranges. One counting pass
// finds the bin that holds the median; only that bin's values, a few
// percent of them for a spread of values, are then partitioned.
double upper_median(std::vector<double>& v) {
  const std::size_t k = v.size() / 2;
  constexpr int kShift = 48;
  constexpr std::size_t kBins = std::size_t{1} << (64 - kShift);
  // Fewer values than bins: partitioning them all costs less than the count.
  if (v.size() < kBins) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  }
  auto bin = [](double x) {
    return static_cast<std::size_t>(std::bit_cast<std::uint64_t>(x) >> kShift);
  };
  std::vector<std::uint32_t> count(kBins, 0);
  for (const double x : v) ++count[bin(x)];
  std::size_t b = 0, below = 0;  // the median's bin and how many values lie below it
  while (below + count[b] <= k) below += count[b++];
  std::size_t m = 0;  // the bin's values, moved to the front
  for (const double x : v) {
    if (bin(x) == b) v[m++] = x;
  }
  const auto at = v.begin() + static_cast<std::ptrdiff_t>(k - below);
  std::nth_element(v.begin(), at, v.begin() + static_cast<std::ptrdiff_t>(m));
  return *at;
}

}  // namespace wandrec::pipeline
