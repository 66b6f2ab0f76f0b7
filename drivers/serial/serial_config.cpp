// SPDX-License-Identifier: MIT
// [serial] table -> SerialOptions (keys documented in docs/config-drivers.md).
#include "common/toml_reader.hpp"
#include "drivers/serial/wand_link_source.hpp"

namespace wandrec::drivers {

SerialOptions serial_options_from_toml(TomlReader& r) {
  SerialOptions o;
  o.port = r.get("port", o.port);
  if (o.port.empty()) r.fail("port", "must not be empty");
  o.baud = r.get("baud", o.baud);
  if (o.baud <= 0) r.fail("baud", "must be > 0 (got " + std::to_string(o.baud) + ")");
  o.silence_ms = r.get("silence_ms", o.silence_ms);
  if (o.silence_ms < 10)
    r.fail("silence_ms", "must be >= 10 (got " + std::to_string(o.silence_ms) + ")");
  o.reopen_min_ms = r.get("reopen_min_ms", o.reopen_min_ms);
  if (o.reopen_min_ms < 1) r.fail("reopen_min_ms", "must be >= 1");
  o.reopen_max_ms = r.get("reopen_max_ms", o.reopen_max_ms);
  if (o.reopen_max_ms < o.reopen_min_ms) r.fail("reopen_max_ms", "must be >= reopen_min_ms");
  r.finish();
  return o;
}

}  // namespace wandrec::drivers
