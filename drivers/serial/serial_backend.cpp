// SPDX-License-Identifier: MIT
#include "drivers/serial/serial_backend.hpp"

#include "drivers/serial/wand_link_source.hpp"
#ifdef WANDREC_HAVE_SERIALPORT
#include "drivers/serial/serial_port.hpp"
#endif

namespace wandrec::drivers {

ButtonBackend serial_backend() {
  return typed_backend<EventSource, SerialOptions>(
      "serial", "serial",
      [](TomlReader& r, const OptionContext&) { return serial_options_from_toml(r); },
      [](const SerialOptions& o, SourceContext&) -> std::unique_ptr<EventSource> {
#ifdef WANDREC_HAVE_SERIALPORT
        return make_serial_event_source(o);
#else
        return make_fd_wand_link_source(o);
#endif
      },
      [](const SerialOptions& o) { return o.port; });
}

}  // namespace wandrec::drivers
