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

// The metrics of a processed recording (counts, compression, the errors
// with rms/max/count): report.json's top-level members and the daemon's
// take record carry the same object.
nlohmann::json metrics_json(const Metrics& m);

nlohmann::json report_json(const Result& r, const Params& params);

}  // namespace wandrec::pipeline
