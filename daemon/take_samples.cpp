// SPDX-License-Identifier: MIT
#include "daemon/take_samples.hpp"

#include <algorithm>
#include <optional>

namespace wandrec::daemon {

pipeline::Samples samples_from_journal(const JournalContents& journal) {
  pipeline::Samples out;
  if (journal.samples.empty()) return out;
  const std::int64_t t0 = journal.samples.front().ts_ns;
  for (const auto& s : journal.samples) {
    if (journal.end && s.ts_ns > journal.end->ts_ns) continue;
    const double t = static_cast<double>(s.ts_ns - t0) * 1e-9;
    if (!out.empty() && t <= out.back().t) continue;
    pipeline::Sample x;
    x.t = t;
    x.p = s.p;
    x.q = s.q;
    out.push_back(x);
  }
  return out;
}

namespace {
std::size_t samples_within(const pipeline::Samples& samples, double start, double end) {
  return static_cast<std::size_t>(std::count_if(
      samples.begin(), samples.end(), [&](const auto& s) { return s.t >= start && s.t <= end; }));
}
}  // namespace

MarkedSections sections_from_marks(const std::vector<JournalMark>& marks, std::int64_t t0_ns,
                                   const pipeline::Samples& samples, int degree) {
  MarkedSections out;
  if (samples.empty()) return out;
  const double last = samples.back().t;
  std::optional<double> open;
  auto close_at = [&](double end) {
    const double start = std::max(0.0, *open);
    end = std::min(end, last);
    const std::size_t n = samples_within(samples, start, end);
    if (end > start && n >= static_cast<std::size_t>(degree) + 2) {
      out.sections.push_back(pipeline::Section{start, end, degree});
    } else {
      out.warnings.push_back("marked section " + std::to_string(start) + ".." +
                             std::to_string(end) + " s has " + std::to_string(n) +
                             " samples, too few for degree " + std::to_string(degree) +
                             "; dropped");
    }
    open.reset();
  };
  for (const auto& m : marks) {
    const double t = static_cast<double>(m.ts_ns - t0_ns) * 1e-9;
    if (m.open) {
      open = t;
    } else if (open) {
      close_at(t);
    }
  }
  if (open) close_at(last);
  return out;
}

}  // namespace wandrec::daemon
