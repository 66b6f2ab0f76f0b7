// SPDX-License-Identifier: MIT
#pragma once
// What a recorded journal means for the pipeline, as pure functions:
// its pose samples as pipeline samples, its section marks as smoothing
// sections. No I/O; any thread.
#include <cstdint>
#include <string>
#include <vector>

#include "daemon/journal.hpp"
#include "pipeline/params.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::daemon {

// The journal's samples up to its end record, timed in seconds since the
// first sample, with strictly increasing times (a sample not later than
// the one before it is dropped).
pipeline::Samples samples_from_journal(const JournalContents& journal);

struct MarkedSections {
  std::vector<pipeline::Section> sections;
  std::vector<std::string> warnings;  // one per dropped section
};

// Open/close marks as sections of `degree`, in seconds since `t0_ns` (the
// first sample's time). A close without an open is ignored; a section left
// open ends at the last sample; sections are clipped to [0, last sample].
// A section holding fewer than degree + 2 samples is dropped with a
// warning.
MarkedSections sections_from_marks(const std::vector<JournalMark>& marks, std::int64_t t0_ns,
                                   const pipeline::Samples& samples, int degree);

}  // namespace wandrec::daemon
