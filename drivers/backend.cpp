// SPDX-License-Identifier: MIT
#include "drivers/backend.hpp"

#include "common/toml_reader.hpp"

namespace wandrec::drivers {

std::filesystem::path OptionContext::path(TomlReader& r, std::string_view key) const {
  const auto v = r.get_string(key);
  if (!v) r.fail("", "missing key \"" + std::string(key) + "\"");
  if (v->empty()) r.fail(key, "must not be empty");
  const std::filesystem::path p(*v);
  return p.is_absolute() ? p : (base_dir / p).lexically_normal();
}

}  // namespace wandrec::drivers
