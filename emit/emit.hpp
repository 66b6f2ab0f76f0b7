// SPDX-License-Identifier: MIT
#pragma once
// Script and file output of a keyframe result (docs/emitters.md).
// EmitInput is a plain value the caller fills (the CLI and the daemon from a
// pipeline result); emit_files() renders every requested format in memory
// first and then writes each file atomically, so a bad input or a crash never
// leaves half a script. Every format reproduces pipeline::evaluate exactly
// (glTF within float32 precision). Stateless and thread-safe.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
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

// The frame the keyframe positions and orientations are given in.
//  - Camera: the camera frame (OpenCV): x right, y down, z forward.
//  - World: the world frame of [world_from_camera] (wandrec calibrate
//    world): +Z up, x and y on the floor, right-handed.
// mrs/Lua/JS/JSON/CSV keep this frame in mm; glTF and BVH convert it to
// their ecosystem's +Y up, metres, right-handed (yup_from_input).
enum class Frame { Camera, World };

const char* to_string(Frame f);
// What the input frame's axes point to, as the outputs state them (x, y, z):
// camera "right", "down", "forward"; world "horizontal", "horizontal", "up".
std::array<const char*, 3> axis_directions(Frame f);
// "camera" or "world"; anything else throws std::invalid_argument.
Frame parse_frame(std::string_view s);

// The rotation taking input-frame coordinates to glTF/BVH's +Y up frame:
// camera (x, y, z) -> (x, -y, -z), so the default glTF view (looking down
// -Z, +Y up) shows what the camera saw; world (X, Y, Z) -> (X, Z, -Y), the
// Z-up to Y-up conversion Blender's importers undo.
Eigen::Matrix3d yup_from_input(Frame f);

// glTF translation sampling: the exact CUBICSPLINE of the curve (rate 0),
// or LINEAR position and rotation baked at rate_hz (Blender's importer
// drops CUBICSPLINE tangents).
struct GltfSampling {
  double rate_hz = 0.0;  // 0 = cubic
  bool cubic() const { return rate_hz == 0.0; }
};
// "cubic" or "linear:HZ" (HZ finite, 1..10000); otherwise throws
// std::invalid_argument naming the text.
GltfSampling parse_gltf_sampling(std::string_view s);
std::string to_string(const GltfSampling& s);

// The wand cube drawn as the glTF node's mesh: edge in mm, the tag id on
// each face +x, -x, +y, -y, +z, -z (-1 for none); each face's colour
// follows its id (tag_colour).
struct WandMesh {
  double edge_mm = 50.0;
  std::array<int, 6> face_ids{0, 1, 2, 3, 4, 5};
};
// Linear RGB in 0..1 of a tag id (grey for -1); distinct for ids 0..5.
Eigen::Vector3d tag_colour(int id);

// How the scripts are written, whatever the recording: the user's choices
// (flags of `wandrec process`, the daemon's [emit] table).
struct EmitSettings {
  Playback playback;             // defaults written into mrs/Lua/JS/JSON
  double curve_rate_hz = 100.0;  // dense sampling of the curve for JSON/CSV
  Frame frame = Frame::Camera;   // of keyframes and origin
  GltfSampling gltf_sampling;    // glTF/GLB translation and rotation samplers
  bool gltf_mesh = true;         // draw the wand cube on the glTF node
  WandMesh mesh;
  double bvh_rate_hz = 60.0;  // BVH frame rate
};

// What the emitters write: a recording's keyframes under the settings.
// Units are fixed: positions mm, velocities mm/s, times s, orientation unit
// quaternions. When `relative` is set the keyframe positions are relative to
// `origin` (world = origin + p); otherwise they are world coordinates and
// `origin` records the recording's start point only.
struct EmitInput : EmitSettings {
  std::string name;  // validate_name(); names the files and the method
  pipeline::Keyframes keyframes;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  bool relative = true;
  std::string source;  // free provenance text (recording path, ...)
  // Recording clock time (s) of method time 0 (pipeline::Result's
  // start_time_s); glTF's time_offset_s is start_time_s + t_first.
  double start_time_s = 0.0;
};

// The input for a processed recording: its keyframes, origin and start
// time, under `name` with `source` as provenance, written with `settings`.
EmitInput input_from(const pipeline::Result& r, std::string name, std::string source,
                     const EmitSettings& settings = {});

enum class Format { Mrs, Lua, Js, Gltf, Glb, Bvh, Json, Csv };

const char* to_string(Format f);

// "mrs,lua,js,gltf,glb,bvh,json,csv" (any subset, any order, spaces around names
// allowed, duplicates kept once). Unknown or empty names throw
// std::invalid_argument naming the offending entry and the valid names.
std::vector<Format> parse_formats(std::string_view list);

// Letters, digits, '_' and '-' only (no paths, no dots), 1..128 characters;
// otherwise throws std::invalid_argument saying why.
void validate_name(std::string_view name);

// Checks everything an emitter relies on: valid name, >= 1 keyframe, finite
// values, strictly increasing times, unit quaternions (|q| within 1e-6 of 1),
// time_scale > 0, curve_rate_hz > 0, bvh_rate_hz in 1..10000, mesh edge
// finite and > 0, valid glTF sampling. Throws std::invalid_argument naming the
// keyframe and field.
void validate_input(const EmitInput& in);

// The file names emit_files writes for a format (js and csv give two).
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
std::string render_js(const EmitInput& in);    // NAME.js, an ES module
std::string render_cjs(const EmitInput& in);   // NAME.cjs, CommonJS (or a classic script)
std::string render_gltf(const EmitInput& in);  // .gltf text, buffer as a data URI
std::string render_glb(const EmitInput& in);   // binary glTF (GLB container)
std::string render_bvh(const EmitInput& in);
std::string render_json(const EmitInput& in);
std::string render_csv_keyframes(const EmitInput& in);
std::string render_csv_curve(const EmitInput& in);

// How far the baked LINEAR glTF samplers (in.gltf_sampling) are from the
// curve: position (mm) and rotation (deg), the float32 data interpolated as
// glTF does (lerp, slerp) at 16 instants per bake interval. All zero for
// cubic sampling (its difference is float32 rounding only).
struct BakeError {
  double rate_hz = 0.0;
  std::size_t samples = 0;  // keyframes of the baked samplers
  double position_max_mm = 0.0, position_rms_mm = 0.0;
  double rotation_max_deg = 0.0;
};
BakeError gltf_bake_error(const EmitInput& in);

// Method time for caller clock time `now` (see Playback); t_first/t_last
// are the first and last keyframe times.
double method_time(const Playback& call, double t_first, double t_last, double now);

// The times at which JSON/CSV sample the curve: t_first + i / rate while
// below t_last, then t_last.
std::vector<double> curve_times(const EmitInput& in);

}  // namespace wandrec::emit
