// SPDX-License-Identifier: MIT
#pragma once
// The serial wand-link back end: buttons.source = "serial", options in the
// top-level [serial] table (SerialOptions). The port is opened through
// libserialport when built with WANDREC_WITH_SERIALPORT, else as a plain
// tty file descriptor.
#include "drivers/backend.hpp"

namespace wandrec::drivers {

ButtonBackend serial_backend();

}  // namespace wandrec::drivers
