// SPDX-License-Identifier: MIT
#pragma once
// Builds the frame and button sources named by the config ([camera] source,
// [buttons] source) through the back-end registry (drivers/registry.hpp).
// Replay sources share one ReplayClock; at fast pace the tracker stage runs
// lossless so poses and events keep file order. Throws the source's own
// error (InputError with file:line:column, ...) when its input is bad. The
// sources are created stopped.
#include <memory>

#include "daemon/config.hpp"
#include "drivers/event_source.hpp"
#include "drivers/frame.hpp"
#include "drivers/replay/replay_clock.hpp"

namespace wandrec::daemon {

struct Sources {
  std::shared_ptr<drivers::ReplayClock> clock;  // null without a replay source
  std::unique_ptr<drivers::FrameSource> frames;
  std::unique_ptr<drivers::EventSource> events;
  bool lossless = false;  // the tracker stage must not drop frames
};

Sources make_sources(const DaemonConfig& config);

}  // namespace wandrec::daemon
