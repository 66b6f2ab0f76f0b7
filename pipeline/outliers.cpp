// SPDX-License-Identifier: MIT
#include "pipeline/outliers.hpp"

#include <algorithm>
#include <cmath>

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

namespace {

enum class Verdict : unsigned char { None, Accept, Reject };

// A trusted run has more than this many samples.
constexpr std::size_t kTrustedRun = 6;

// How far sample `i` may be from its prediction out of samples `a` (the
// nearer) and `b`: what an acceleration of `accel` can bend the path over
// the extrapolation, plus 5 standard deviations of the noise of the three
// samples (the prediction a + r (a - b) has variance ((1+r)^2 + r^2) sigma^2
// per axis, the sample its own sigma^2; three axes).
double allowance(double step, double base, double accel, double noise) {
  const double r = step / base;
  return 0.5 * accel * step * (step + base) +
         5.0 * noise * std::sqrt(3.0 * (1.0 + (1.0 + r) * (1.0 + r) + r * r));
}

// The last two samples of a run and its length.
struct RunEnd {
  std::size_t size = 0;
  std::size_t last = 0, before = 0;
  void push(std::size_t i) {
    before = last;
    last = i;
    ++size;
  }
};

// One pass over the samples, forward or backward: every sample is predicted
// by linear extrapolation of the last two the pass trusts, and accepted
// when within the allowance (and, once the chain is a trusted run, within
// the speed rule of the last one). A run of rejected samples that agree
// among themselves for longer than kTrustedRun replaces the chain: the pass
// had followed a wrong start. The first two samples of a chain get no verdict.
std::vector<Verdict> one_pass(const Samples& s, bool forward, const GateSettings& g) {
  const std::size_t n = s.size();
  std::vector<Verdict> v(n, Verdict::None);
  RunEnd chain;         // the samples trusted, in pass order
  RunEnd pending;       // rejected since the last accepted one
  std::size_t run = 0;  // accepted samples in a row, anchors included
  auto fits = [&](std::size_t i, std::size_t a, std::size_t b, bool speed_rule) {
    const double step = std::abs(s[i].t - s[a].t), base = std::abs(s[a].t - s[b].t);
    const Eigen::Vector3d pred = s[a].p + (step / base) * (s[a].p - s[b].p);
    if ((s[i].p - pred).norm() > allowance(step, base, g.accel_mm_s2, g.noise_mm)) return false;
    if (!speed_rule) return true;
    return (s[i].p - s[a].p).norm() <= g.speed_mm_s * step + 5.0 * g.noise_mm * std::sqrt(6.0);
  };
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = forward ? k : n - 1 - k;
    if (chain.size < 2) {
      chain.push(i);
      ++run;
      continue;
    }
    if (fits(i, chain.last, chain.before, run > kTrustedRun)) {
      v[i] = Verdict::Accept;
      chain.push(i);
      ++run;
      pending = {};
      continue;
    }
    v[i] = Verdict::Reject;
    // Does the rejected run hold together on its own?
    if (pending.size >= 2 && !fits(i, pending.last, pending.before, false)) pending = {};
    pending.push(i);
    if (pending.size > kTrustedRun) {
      chain = pending;
      run = pending.size;
      pending = {};
    }
  }
  return v;
}

}  // namespace

OutlierResult gate_outliers(const Samples& input, const GateSettings& g) {
  const std::size_t n = input.size();
  const std::vector<Verdict> fwd = one_pass(input, true, g);
  const std::vector<Verdict> bwd = one_pass(input, false, g);
  OutlierResult r;
  r.kept.reserve(n);
  std::size_t from = 0;  // the first sample not yet kept or removed
  auto keep_to = [&](std::size_t end) {
    r.kept.insert(r.kept.end(), input.begin() + static_cast<std::ptrdiff_t>(from),
                  input.begin() + static_cast<std::ptrdiff_t>(end));
  };
  for (std::size_t i = 0; i < n; ++i) {
    const bool outlier = fwd[i] != Verdict::Accept && bwd[i] != Verdict::Accept &&
                         (fwd[i] == Verdict::Reject || bwd[i] == Verdict::Reject);
    if (outlier) {
      keep_to(i);
      from = i + 1;
      r.removed.push_back(i);
    }
  }
  keep_to(n);
  return r;
}

}  // namespace wandrec::pipeline
