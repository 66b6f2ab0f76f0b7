// SPDX-License-Identifier: MIT
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/number_format.hpp"

TEST(NumberFormat, ShortestRoundTrip) {
  EXPECT_EQ(wandrec::format_double(0.1), "0.1");
  EXPECT_EQ(wandrec::format_double(-0.0), "0");
  EXPECT_EQ(wandrec::format_double(115.0), "115");
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> d(-1e6, 1e6);
  for (int i = 0; i < 10000; ++i) {
    double v = d(rng);
    EXPECT_EQ(std::stod(wandrec::format_double(v)), v);
  }
  EXPECT_THROW(wandrec::format_double(NAN), std::domain_error);
}
