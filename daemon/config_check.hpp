// SPDX-License-Identifier: MIT
#pragma once
// `wandrecd --check-config`: beyond the TOML itself, every check the
// daemon's start-up makes, without starting or creating anything: the
// sources and every file the config names (cube, camera intrinsics, replay
// frames.csv and events.csv) loaded exactly as the daemon does, the
// tracker built, the spool a writable directory no other daemon holds,
// the control socket path usable and its group present, the status LED
// opened, the upload link's TLS files (readable, key matching certificate,
// certificate signed by the CA and valid now); and a short human-readable
// summary of the effective settings.
#include <string>

#include "daemon/config.hpp"

namespace wandrec::daemon {

// Throws the loader's error (file:line:column) on the first bad input.
void check_inputs(const DaemonConfig& config);
std::string summary(const DaemonConfig& config);

}  // namespace wandrec::daemon
