// SPDX-License-Identifier: MIT
// Fuzz target: the TOML configurations, the daemon's (daemon/config.hpp,
// which reads every driver's table and the [pipeline] table through
// pipeline/io/params_io.hpp) and, on the same text taken as a [pipeline]
// table, the pipeline parameters alone (what `wandrec process --params`
// reads). Any input is a configuration or an InputError that names the
// file and a line; never another exception, a crash or a hang.
#include "daemon/config.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "common/toml_reader.hpp"
#include "pipeline/io/params_io.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace wandrec;

namespace {
void check_error(const InputError& e) {
  FUZZ_CHECK(e.file() == "fuzz.toml" && e.line() > 0 && !e.message().empty());
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const daemon::DaemonConfig c = daemon::parse_config(text, "fuzz.toml", "/nonexistent/etc");
    FUZZ_CHECK(!c.formats.empty());
  } catch (const InputError& e) {
    check_error(e);
  }
  try {
    const toml::table root = parse_toml_text(text, "fuzz.toml");
    TomlReader r(root, "fuzz.toml");
    (void)pipeline::params_from_toml(r);
  } catch (const InputError& e) {
    check_error(e);
  }
  return 0;
}
