// SPDX-License-Identifier: MIT
#pragma once
// `wandrecd --check-config`: beyond the TOML itself, load every file the
// config names (cube, camera intrinsics, replay frames.csv and events.csv)
// exactly as the daemon would, without starting anything; and a short
// human-readable summary of the effective settings.
#include <string>

#include "daemon/config.hpp"

namespace wandrec::daemon {

// Throws the loader's error (file:line:column) on the first bad input.
void check_inputs(const DaemonConfig& config);
std::string summary(const DaemonConfig& config);

}  // namespace wandrec::daemon
