// SPDX-License-Identifier: MIT
#pragma once
// Params from a TOML [pipeline] table and as JSON (report.json
// "parameters", the studio's API); the keys are listed in docs/formats.md.
#include <nlohmann/json.hpp>
#include <optional>

#include "common/toml_reader.hpp"
#include "pipeline/params.hpp"

namespace wandrec::pipeline {

// Reads the keys of a [pipeline] table; unknown keys and bad values are
// InputErrors with file:line:col and key. Calls table.finish(). The keys
// not given keep the defaults of the table's `method` (defaults_for), or of
// `method` when given (a command-line --method overriding the file's).
Params params_from_toml(wandrec::TomlReader& table, std::optional<Method> method = std::nullopt);

// Every parameter, defaults included, under the TOML key names.
nlohmann::json params_to_json(const Params& p);

}  // namespace wandrec::pipeline
