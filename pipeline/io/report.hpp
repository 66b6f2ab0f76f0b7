// SPDX-License-Identifier: MIT
#pragma once
// The files of a processed recording (docs/formats.md): report.json and
// the sample CSVs next to it.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "pipeline/process.hpp"

namespace wandrec::pipeline {

// Writes optimized.csv, keyframes.csv, reproduced.csv and report.json into
// `dir` (created if needed), each atomically. The members of `extra` (an
// object: what a caller measured beyond the pipeline, such as `wandrec
// process`'s gltf_bake) are added to report.json's.
void write_outputs(const Result& r, const Params& params, const std::filesystem::path& dir,
                   const nlohmann::json& extra = nlohmann::json::object());

// The metrics of a processed recording (counts, compression, the errors
// with rms/max/count): report.json's top-level members and the daemon's
// take record carry the same object.
nlohmann::json metrics_json(const Metrics& m);

// The smoothing sections as fitted (times, degree, the first sample and the
// number of samples, the continuity to the next, the residual): report.json's
// `sections_fitted` and the studio's `sections`.
nlohmann::json sections_json(const Result& r);

nlohmann::json report_json(const Result& r, const Params& params);

}  // namespace wandrec::pipeline
