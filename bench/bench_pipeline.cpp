// SPDX-License-Identifier: MIT
// The whole motion pipeline (process(): outliers, joined smoothing sections,
// keyframes, error bound, reproduction, metrics) on a synthetic hand-held
// recording at 120 Hz: with fixed sections on 1k, 10k, 72k (10 minutes) and
// 100k samples, and with the defaults on 10k, 72k and 1M (2.3 hours).
// Expect linear growth (the Complexity lines report the fitted order).
// Runs reuse the memory the run before freed, as in `wandrec studio`
// (common/heap_reuse.hpp); a run in a fresh process faults its arrays in.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "common/heap_reuse.hpp"
#include "pipeline/process.hpp"

namespace {
wandrec::pipeline::Samples recording(std::size_t n) {
  wandrec::pipeline::Samples s(n);
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / 120.0;
    s[i].t = t;
    s[i].p = {200 * std::sin(0.9 * t) + 40 * std::sin(3.1 * t + 1), 150 * std::cos(0.7 * t),
              80 * std::sin(1.7 * t) + 20 * std::cos(5.3 * t)};
    s[i].p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    s[i].q =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * std::sin(0.3 * t), Eigen::Vector3d::UnitZ()));
  }
  return s;
}

// Times `once` (a pipeline::Result per call) and reports its keyframe count.
template <class Once>
void time_runs(benchmark::State& state, const Once& once) {
  std::size_t keyframes = 0;
  for (auto _ : state) {
    const auto r = once();
    keyframes = r.keyframes.size();
    benchmark::DoNotOptimize(r.metrics.vs_input.position_mm.rms);
  }
  state.counters["keyframes"] = static_cast<double>(keyframes);
}

void run(benchmark::State& state, const wandrec::pipeline::Params& p) {
  const auto in = recording(static_cast<std::size_t>(state.range(0)));
  time_runs(state, [&] { return wandrec::pipeline::process(in, p); });
  state.SetComplexityN(state.range(0));
}
}  // namespace

// Fixed sections of 2 s, degree 5, error bound 1 mm.
static void BM_Process(benchmark::State& state) {
  wandrec::pipeline::Params p;
  p.rd_mm_s = 5000;
  p.section_length_s = 2.0;
  p.section_degree = 5;
  p.tolerance_mm = 1.0;
  run(state, p);
}
BENCHMARK(BM_Process)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(72000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);

// The defaults of wandrec process and wandrecd: section length chosen by
// cross-validation, error bounds 0.5 mm and 0.5 deg, breaks on.
static void BM_ProcessDefaults(benchmark::State& state) {
  run(state, wandrec::pipeline::Params{});
}
BENCHMARK(BM_ProcessDefaults)
    ->Arg(10000)
    ->Arg(72000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);

// The keyframe stage alone with the defaults (finish_take on a kept
// smoothing stage, copied for every run): what the studio runs when only
// R_K, the inflection test or the bounds change.
static void BM_FinishTakeDefaults(benchmark::State& state) {
  const auto in = recording(static_cast<std::size_t>(state.range(0)));
  const wandrec::pipeline::Params p;
  const wandrec::pipeline::SmoothedTake stage = wandrec::pipeline::smooth_take(in, p);
  time_runs(state, [&] { return wandrec::pipeline::finish_take(stage, p); });
}
BENCHMARK(BM_FinishTakeDefaults)->Arg(36000)->Arg(72000)->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  wandrec::reuse_freed_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
