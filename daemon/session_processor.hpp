// SPDX-License-Identifier: MIT
#pragma once
// Turns a recorded session into its outputs: journal -> raw samples
// (samples.csv) -> pipeline (optimized.csv, keyframes.csv, reproduced.csv,
// report.json) -> emitted scripts (out/) -> every file of out/ enqueued
// into the outbox -> session.json "processed". Recovered journals (crash,
// corrupt tail) are processed up to their last good record.
//
// Positions are relative to the take's first optimised sample unless
// [emit] relative is false (or [pipeline] world is true): then they stay
// world coordinates. Section marks of the take become smoothing sections
// (degree pipeline.section_degree) replacing the config's own sections; a
// section too short for its degree is dropped with a warning.
//
// A step on files: process_session() may run on any thread; the
// SessionStore serialises session.json writes. The take moves recorded ->
// processing -> processed | incomplete | empty | failed (the message
// kept); errors never throw out. When the outbox cannot take a file (I/O:
// full, out of descriptors, its directory gone) the take goes back to
// recorded, to be processed again. A take whose journal lacks samples the
// recorder took (refused by a full disk, a bad record skipped, a tail lost
// to a power cut) is processed from what is left and ends "incomplete",
// with a warning naming how many samples were lost.
#include <functional>
#include <string>

#include "daemon/config.hpp"
#include "daemon/session_store.hpp"

namespace wandrec::net {
class Outbox;
}

namespace wandrec::daemon {

using ProgressFn =
    std::function<void(const std::string& session, int step, int steps, const std::string& what)>;

struct ProcessOutcome {
  // Processed, Incomplete, Empty or Failed; Recorded when the outbox
  // refused a file (I/O error): the take is to be processed again.
  TakeStatus status = TakeStatus::Failed;
  std::size_t samples = 0;
  std::size_t samples_lost = 0;  // > 0: Incomplete (or Empty)
  std::size_t keyframes = 0;
  std::size_t files = 0;  // enqueued
  std::string error;
};

ProcessOutcome process_session(SessionStore& store, const std::string& id,
                               const DaemonConfig& config, net::Outbox* outbox,
                               const ProgressFn& progress);

}  // namespace wandrec::daemon
