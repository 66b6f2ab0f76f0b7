// SPDX-License-Identifier: MIT
#pragma once
// Logging setup for wandrecd (spdlog): to the journal (with priorities, via
// spdlog's systemd sink) when stderr is connected to journald, to stderr
// otherwise. Call once at start, before other threads exist.
#include <string>

namespace wandrec::daemon {

// `level`: trace, debug, info, warn, error. Returns "journald" or "stderr".
std::string setup_logging(const std::string& level);

}  // namespace wandrec::daemon
