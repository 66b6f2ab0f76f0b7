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
// field, positions in mm rounded to 4 decimals, velocities in mm/s to 3,
// angles in degrees to 4, times in s to 6, quaternions to 7 (trailing zeros
// left out, -0 written as 0). Keyframes, metrics and
// section times are written exactly (shortest round-trip form).
//
// For display the optimised and reproduced layers can be decimated
// (display_indices): only the samples that change what a screen of a given
// width shows are sent, with their indices and the layer's full count.
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/io/params_io.hpp"
#include "pipeline/params.hpp"
#include "pipeline/process.hpp"

namespace wandrec::studio {

// Throws std::invalid_argument naming the key for a wrong type or value
// (also everything pipeline::validate refuses).
pipeline::Params params_from_json(const nlohmann::json& j, const pipeline::Params& base = {});

// {"t":[..],"x":..,"y":..,"z":..,"qw":..,"qx":..,"qy":..,"qz":..} of the raw samples.
std::string samples_json(const pipeline::Samples& samples);

// The samples that draw a dense layer of n samples on `buckets` buckets
// (about one per pixel column): the first and the last sample, the first
// sample of each bucket (bucket b holds samples [b n / buckets, (b + 1) n /
// buckets)) and, in each of `columns` (n values each, NaN where the layer
// has no value), the samples of the bucket's minimum and maximum; and every
// index of `keep` (indices >= n are ignored). Sorted, each index once.
// Every index 0..n-1 when buckets == 0 or n <= 2 * buckets.
std::vector<std::size_t> display_indices(const std::vector<std::vector<double>>& columns,
                                         std::size_t n, std::size_t buckets,
                                         const std::vector<std::size_t>& keep = {});

// The whole result: metrics, keyframes, optimised and reproduced columns,
// outlier indices, fitted sections, origin, warnings, parameters, and
// `pipeline_ms` (time spent in pipeline::process).
//
// Each dense layer carries "count", its number of samples. With buckets > 0
// and a take longer than 2 * buckets samples, the layers are decimated to
// the same input samples: display_indices over the input times of the
// reproduced and optimised columns (position, velocity, Euler angles; the
// optimised ones NaN at outliers), keeping every keyframe, the first and
// last sample of every fitted section and every outlier. A decimated
// layer's "index" column gives the index of each row in the full layer
// (into the optimised samples for "optimized", into the input for
// "reproduced"). Keyframes, metrics and sections are never decimated.
//
// `optimized_euler`, when given, holds euler_deg(r.optimized), kept by a
// caller that finishes one smoothed take again and again (the optimised
// samples do not change then); otherwise they are worked out here.
std::string result_json(const pipeline::Result& r, const pipeline::Params& params,
                        double pipeline_ms, std::size_t buckets = 0,
                        const std::vector<Eigen::Vector3d>* optimized_euler = nullptr);

// The Euler angles (x-y-z, degrees) of the samples' orientations, as the
// dense layers give them.
std::vector<Eigen::Vector3d> euler_deg(const pipeline::Samples& s);

}  // namespace wandrec::studio
