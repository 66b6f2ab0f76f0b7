// SPDX-License-Identifier: MIT
#pragma once
// The JSON documents of the studio's API (docs/studio.md): parameters in,
// samples and pipeline results out. Pure functions, no I/O.
//
// Parameters use the key names of the TOML [pipeline] table and of
// report.json's "parameters" (pipeline::params_to_json), so a report's
// parameters can be sent back unchanged. Missing keys keep `base`.
//
// Dense arrays (samples, optimised, reproduced) are columns: one array per
// field, positions in mm with 4 decimals, velocities in mm/s with 3,
// angles in degrees with 4, times in s with 6. Keyframes, metrics and
// section times are written exactly (shortest round-trip form).
#include <nlohmann/json.hpp>
#include <string>

#include "pipeline/io/params_io.hpp"
#include "pipeline/params.hpp"
#include "pipeline/process.hpp"

namespace wandrec::studio {

// Throws std::invalid_argument naming the key for a wrong type or value
// (also everything pipeline::validate refuses).
pipeline::Params params_from_json(const nlohmann::json& j, const pipeline::Params& base = {});

// {"t":[..],"x":..,"y":..,"z":..,"qw":..,"qx":..,"qy":..,"qz":..} of the raw samples.
std::string samples_json(const pipeline::Samples& samples);

// The whole result: metrics, keyframes, optimised and reproduced columns,
// outlier indices, fitted sections, origin, warnings, parameters, and
// `pipeline_ms` (time spent in pipeline::process).
std::string result_json(const pipeline::Result& r, const pipeline::Params& params,
                        double pipeline_ms);

}  // namespace wandrec::studio
