// SPDX-License-Identifier: MIT
// Evaluation of the keyframe curve: cost per evaluated time.
#include <benchmark/benchmark.h>

#include <cmath>

#include "pipeline/bezier.hpp"

static void BM_EvaluateCurve(benchmark::State& state) {
  std::vector<wandrec::pipeline::Keyframe> k(static_cast<std::size_t>(state.range(0)));
  for (std::size_t i = 0; i < k.size(); ++i) {
    k[i].s.t = static_cast<double>(i);
    k[i].s.p = Eigen::Vector3d(std::sin(i), std::cos(i), 0.1 * i);
    k[i].s.v = Eigen::Vector3d(std::cos(i), -std::sin(i), 0.1);
  }
  double t = 0;
  const double end = static_cast<double>(k.size() - 1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(wandrec::pipeline::evaluate(k, t));
    t += 0.37;
    if (t > end) t -= end;
  }
}
BENCHMARK(BM_EvaluateCurve)->Arg(16)->Arg(1024);
