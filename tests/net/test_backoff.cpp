// SPDX-License-Identifier: MIT
// The reconnect backoff as a pure function: exponential growth, cap, jitter
// bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "daemon/net/uploader.hpp"

namespace wandrec::net {
namespace {
using std::chrono::milliseconds;

TEST(Backoff, CeilingDoublesUntilTheCap) {
  const BackoffParams p{milliseconds(100), 2.0, milliseconds(1000), 0.5};
  const std::int64_t expect[] = {100, 200, 400, 800, 1000, 1000};
  for (unsigned a = 0; a < 6; ++a) EXPECT_EQ(backoff_ceiling(p, a).count(), expect[a]) << a;
  EXPECT_EQ(backoff_ceiling(p, 5000).count(), 1000);  // no overflow for huge attempts
  const BackoffParams q{milliseconds(50), 3.0, milliseconds(100000), 0.0};
  EXPECT_EQ(backoff_ceiling(q, 4).count(), 50 * 81);
}

TEST(Backoff, JitterSpansTheDocumentedInterval) {
  const BackoffParams p{milliseconds(100), 2.0, milliseconds(1000), 0.5};
  for (unsigned a = 0; a < 6; ++a) {
    const auto c = backoff_ceiling(p, a).count();
    EXPECT_EQ(backoff_delay(p, a, 1.0).count(), c);
    EXPECT_EQ(backoff_delay(p, a, 0.0).count(), c / 2);
    EXPECT_EQ(backoff_delay(p, a, 0.5).count(), static_cast<std::int64_t>(std::floor(c * 0.75)));
  }
  // Out-of-range draws are clamped.
  EXPECT_EQ(backoff_delay(p, 0, -3.0).count(), 50);
  EXPECT_EQ(backoff_delay(p, 0, 7.0).count(), 100);
  const BackoffParams none{milliseconds(100), 2.0, milliseconds(1000), 0.0};
  EXPECT_EQ(backoff_delay(none, 2, 0.1).count(), 400);
  const BackoffParams full{milliseconds(100), 2.0, milliseconds(1000), 1.0};
  EXPECT_EQ(backoff_delay(full, 2, 0.0).count(), 0);
}

TEST(Backoff, RandomDrawsStayInBoundsAndSpreadOut) {
  const BackoffParams p{milliseconds(200), 2.0, milliseconds(30000), 0.5};
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (unsigned a = 0; a < 10; ++a) {
    const auto c = backoff_ceiling(p, a).count();
    std::int64_t lo = c, hi = 0;
    for (int i = 0; i < 500; ++i) {
      const auto d = backoff_delay(p, a, unit(rng)).count();
      ASSERT_GE(d, c / 2) << a;
      ASSERT_LE(d, c) << a;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    // 500 uniform draws cover most of the interval [c/2, c].
    EXPECT_GT(hi - lo, (c / 2) * 8 / 10) << a;
  }
}

}  // namespace
}  // namespace wandrec::net
