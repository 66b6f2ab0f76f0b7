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

TEST(NumberFormat, SecondsAsExactNanoseconds) {
  using wandrec::parse_seconds_ns;
  EXPECT_EQ(parse_seconds_ns("1700000000.033333"), 1700000000033333000);
  EXPECT_EQ(parse_seconds_ns("0.266667"), 266667000);
  EXPECT_EQ(parse_seconds_ns("+12"), 12000000000);
  EXPECT_EQ(parse_seconds_ns("-2.5"), -2500000000);
  EXPECT_EQ(parse_seconds_ns("1.5e-3"), 1500000);
  EXPECT_EQ(parse_seconds_ns("17E8"), 1700000000000000000);
  EXPECT_EQ(parse_seconds_ns(".5"), 500000000);
  EXPECT_EQ(parse_seconds_ns("3."), 3000000000);
  EXPECT_EQ(parse_seconds_ns("000000000000000000000007"), 7000000000);
  // Past the ninth decimal: rounded half away from zero.
  EXPECT_EQ(parse_seconds_ns("0.0000000005"), 1);
  EXPECT_EQ(parse_seconds_ns("0.00000000049999"), 0);
  EXPECT_EQ(parse_seconds_ns("-0.0000000015"), -2);
  EXPECT_EQ(parse_seconds_ns("0.12345678901234567890123"), 123456789);
  EXPECT_EQ(parse_seconds_ns("1e-30"), 0);
  EXPECT_EQ(parse_seconds_ns("9.2e9"), 9200000000000000000);
  for (const char* bad : {"", ".", "-", "e5", "1e", "1e+", "1.2.3", "1,5", "nan", "inf", "0x10",
                          " 1", "1 ", "9.3e9", "1e19", "-1e10", "1e99999"}) {
    EXPECT_EQ(parse_seconds_ns(bad), std::nullopt) << bad;
  }
}

TEST(NumberFormat, DescribeNamesNonFiniteValues) {
  EXPECT_EQ(wandrec::describe_double(NAN), "nan");
  EXPECT_EQ(wandrec::describe_double(-INFINITY), "-inf");
  EXPECT_EQ(wandrec::describe_double(0.25), "0.25");
}
