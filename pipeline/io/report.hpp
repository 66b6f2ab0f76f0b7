// SPDX-License-Identifier: MIT
#pragma once
// The files of a processed recording (docs/formats.md): report.json and
// the sample CSVs next to it.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "pipeline/process.hpp"

namespace wandrec::pipeline {

// Writes optimized.csv, keyframes.csv, reproduced.csv and report.json into
// `dir` (created if needed), each atomically.
void write_outputs(const Result& r, const Params& params, const std::filesystem::path& dir);

nlohmann::json report_json(const Result& r, const Params& params);

}  // namespace wandrec::pipeline
