// SPDX-License-Identifier: MIT
#pragma once
// The median of many non-negative numbers (noise levels, sample steps),
// found without sorting or partitioning all of them.
#include <vector>

namespace wandrec::pipeline {

// The element that std::nth_element puts at v.size() / 2 (the upper median)
// when no value is negative or NaN (otherwise some element of v). v must not
// be empty; its order is left unspecified.
double upper_median(std::vector<double>& v);

}  // namespace wandrec::pipeline
