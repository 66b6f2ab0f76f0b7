// SPDX-License-Identifier: MIT
#pragma once
// Script and file output of a keyframe result (docs/emitters.md).
// EmitInput is a plain value the caller fills (the CLI and the daemon from a
// pipeline result); emit_files() renders every requested format in memory
// first and then writes each file atomically, so a bad input or a crash never
// leaves half a script. Every format reproduces pipeline::evaluate exactly
// (glTF within float32 precision). Stateless and thread-safe.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "pipeline/process.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::emit {

// How an object's script calls the method: method time
//   tau = t_first + (now - start) * time_scale
// with tau wrapped into [t_first, t_last) when loop is set; once (the
// default) holds the end poses outside the span.
struct Playback {
  double start = 0.0;       // caller clock time (s) at which the motion starts
  double time_scale = 1.0;  // > 0; 2 plays twice as fast
  bool loop = false;
};

// Units are fixed: positions mm, velocities mm/s, times s, orientation unit
// quaternions. When `relative` is set the keyframe positions are relative to
// `origin` (world = origin + p); otherwise they are world coordinates and
// `origin` records the recording's start point only.
struct EmitInput {
  std::string name;  // validate_name(); names the files and the method
  pipeline::Keyframes keyframes;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  bool relative = true;
  std::string source;            // free provenance text (recording path, ...)
  Playback playback;             // defaults written into mrs/Lua/JS/JSON
  double curve_rate_hz = 100.0;  // dense sampling of the curve for JSON/CSV
};

// The input for a processed recording: its keyframes, origin and frame,
// under `name` with `source` as provenance; playback and curve rate default.
EmitInput input_from(const pipeline::Result& r, std::string name, std::string source);

enum class Format { Mrs, Lua, Js, Gltf, Json, Csv };

const char* to_string(Format f);

// "mrs,lua,js,gltf,json,csv" (any subset, any order, spaces around names
// allowed, duplicates kept once). Unknown or empty names throw
// std::invalid_argument naming the offending entry and the valid names.
std::vector<Format> parse_formats(std::string_view list);

// Letters, digits, '_' and '-' only (no paths, no dots), 1..128 characters;
// otherwise throws std::invalid_argument saying why.
void validate_name(std::string_view name);

// Checks everything an emitter relies on: valid name, >= 1 keyframe, finite
// values, strictly increasing times, unit quaternions (|q| within 1e-6 of 1),
// time_scale > 0, curve_rate_hz > 0. Throws std::invalid_argument naming the
// keyframe and field.
void validate_input(const EmitInput& in);

// The file names emit_files writes for a format (csv gives two).
std::vector<std::string> file_names(std::string_view name, Format f);

// Renders every format, then writes the files atomically into dir (created
// if missing). Returns the files written, in the order of `formats`.
// Throws std::invalid_argument for bad input, std::runtime_error naming the
// path when a write fails.
std::vector<std::filesystem::path> emit_files(const EmitInput& in,
                                              const std::vector<Format>& formats,
                                              const std::filesystem::path& dir);

// In-memory renderers (used by emit_files and by the tests). They assume
// validate_input() passed.
std::string render_mrs(const EmitInput& in);
std::string render_lua(const EmitInput& in);
std::string render_js(const EmitInput& in);
std::string render_gltf(const EmitInput& in);
std::string render_json(const EmitInput& in);
std::string render_csv_keyframes(const EmitInput& in);
std::string render_csv_curve(const EmitInput& in);

// Method time for caller clock time `now` (see Playback); t_first/t_last
// are the first and last keyframe times.
double method_time(const Playback& call, double t_first, double t_last, double now);

// The times at which JSON/CSV sample the curve: t_first + i / rate while
// below t_last, then t_last.
std::vector<double> curve_times(const EmitInput& in);

}  // namespace wandrec::emit
