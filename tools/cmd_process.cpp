// SPDX-License-Identifier: MIT
// `wandrec process`: runs the motion pipeline (pipeline/process.hpp) on a
// sample CSV and writes its outputs. Parameters: defaults, then the
// [pipeline] table of --config FILE, then command-line flags (flags win).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/number_format.hpp"
#include "common/toml_reader.hpp"
#include "emit/emit.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/io/params_io.hpp"
#include "pipeline/io/report.hpp"
#include "pipeline/params.hpp"
#include "pipeline/process.hpp"
#include "tools/command.hpp"
#include "tracker/cube_model.hpp"

namespace wandrec::tools {
namespace {

struct ProcessOptions {
  std::string in;
  std::string out;
  std::string config;
  std::optional<std::string> method;
  std::optional<double> rd, rk, tolerance, angle_tolerance, section_length, inflection_tolerance;
  std::optional<int> section_degree, joint_continuity;
  std::optional<std::string> breaks;
  std::optional<std::string> auto_smoothing;
  std::optional<double> break_sigma, break_jump, break_stop_speed, break_stop_time;
  std::optional<std::string> inflection;
  std::vector<std::string> sections;
  bool world = false;
  bool literal_inflection = false;
  bool no_orientation_smoothing = false;
  // Emitted outputs.
  std::string emit;              // --emit: comma list of formats (emit/emit.hpp)
  std::string name = "motion";   // --name of the emitted method and files
  std::string frame = "camera";  // --frame of the input samples
  std::string gltf_sampling = "cubic";
  std::string gltf_mesh = "on";
  std::string cube;  // --cube: wand cube TOML for the glTF mesh
  double bvh_rate = 60.0;
  double call_start = 0.0;           // --call-start
  double call_scale = 1.0;           // --call-scale
  std::string call_repeat = "once";  // --call-repeat
};

// The flag that sets a parameter, from its TOML key (pipeline::ParamError).
std::string flag_of(const std::string& key) {
  if (key.rfind("sections", 0) == 0) return "--section";
  if (key == "angle_tolerance_deg") return "--angle-tolerance";
  std::string flag = "--" + key;
  for (char& c : flag) c = c == '_' ? '-' : c;
  return flag;
}

[[noreturn]] void fail_param(const pipeline::ParamError& e) {
  throw CommandError("process: " + flag_of(e.key) + ": " + e.message, 2);
}

// --method, checked before the config is read (its defaults apply to it).
std::optional<pipeline::Method> method_flag(const ProcessOptions& o) {
  if (!o.method) return std::nullopt;
  try {
    return pipeline::method_from_string(*o.method);
  } catch (const std::invalid_argument&) {
    throw CommandError("process: --method: expected auto or paper, got '" + *o.method + "'", 2);
  }
}

bool on_off(const std::string& flag, const std::string& v) {
  if (v != "on" && v != "off") {
    throw std::invalid_argument(flag + ": expected on or off, got '" + v + "'");
  }
  return v == "on";
}

pipeline::Params make_params(const ProcessOptions& o) {
  const std::optional<pipeline::Method> method = method_flag(o);
  pipeline::Params p = pipeline::defaults_for(method.value_or(pipeline::Method::Auto));
  if (!o.config.empty()) {
    const toml::table root = parse_toml_file(o.config);
    TomlReader top(root, o.config);
    if (auto t = top.table("pipeline")) p = pipeline::params_from_toml(*t, method);
  }
  try {
    if (o.rd) p.rd_mm_s = *o.rd;
    if (o.rk) p.rk_deg = *o.rk;
    if (o.tolerance) p.tolerance_mm = *o.tolerance;
    if (o.angle_tolerance) p.angle_tolerance_deg = *o.angle_tolerance;
    if (o.section_length) p.section_length_s = *o.section_length;
    if (o.section_degree) p.section_degree = *o.section_degree;
    if (o.joint_continuity) p.joint_continuity = *o.joint_continuity;
    if (o.inflection_tolerance) p.inflection_tolerance_deg = *o.inflection_tolerance;
    if (o.inflection) p.inflection = pipeline::inflection_test_from_string(*o.inflection);
    if (o.literal_inflection) p.inflection = pipeline::InflectionTest::Literal;
    if (o.world) p.world = true;
    if (o.no_orientation_smoothing) p.smooth_orientation = false;
    if (o.breaks) p.breaks = on_off("--breaks", *o.breaks);
    if (o.auto_smoothing) p.auto_smoothing = on_off("--auto-smoothing", *o.auto_smoothing);
    if (o.break_sigma) p.break_sigma = *o.break_sigma;
    if (o.break_jump) p.break_jump_mm_s = *o.break_jump;
    if (o.break_stop_speed) p.break_stop_mm_s = *o.break_stop_speed;
    if (o.break_stop_time) p.break_stop_s = *o.break_stop_time;
    if (!o.sections.empty()) {
      p.sections.clear();
      for (const std::string& s : o.sections) p.sections.push_back(pipeline::parse_section(s));
    }
    pipeline::validate(p);
  } catch (const pipeline::ParamError& e) {
    fail_param(e);
  } catch (const std::invalid_argument& e) {
    throw CommandError(std::string("process: ") + e.what(), 2);
  }
  return p;
}

void print_summary(const pipeline::Result& r, const std::string& out) {
  const pipeline::Metrics& m = r.metrics;
  std::cout << "points " << m.input_points << ", outliers removed " << m.outliers_removed
            << ", kept " << m.kept_points << ", keyframes " << m.keyframes << " (ratio "
            << format_double(m.compression_ratio) << ")\n"
            << "error vs optimized: rms " << format_double(m.vs_optimized.position_mm.rms)
            << " mm, max " << format_double(m.vs_optimized.position_mm.max) << " mm\n"
            << "error vs input:     rms " << format_double(m.vs_input.position_mm.rms)
            << " mm, max " << format_double(m.vs_input.position_mm.max) << " mm\n"
            << "orientation error vs optimized: rms "
            << format_double(m.vs_optimized.orientation_deg.rms) << " deg, max "
            << format_double(m.vs_optimized.orientation_deg.max) << " deg; vs input: rms "
            << format_double(m.vs_input.orientation_deg.rms) << " deg, max "
            << format_double(m.vs_input.orientation_deg.max) << " deg\n"
            << "wrote " << out << "/{optimized.csv,keyframes.csv,reproduced.csv,report.json}\n";
  for (const std::string& w : r.warnings) std::cerr << "warning: " << w << "\n";
}

// --emit / --name, checked before any work. The names must not collide
// with write_outputs' files.
std::vector<emit::Format> emit_formats(const ProcessOptions& o) {
  if (o.emit.empty()) return {};
  try {
    std::vector<emit::Format> formats = emit::parse_formats(o.emit);
    emit::validate_name(o.name);
    for (emit::Format f : formats) {
      for (const std::string& file : emit::file_names(o.name, f)) {
        for (const char* taken :
             {"optimized.csv", "keyframes.csv", "reproduced.csv", "report.json"}) {
          if (file == taken)
            throw std::invalid_argument("--name " + o.name + " would overwrite " + file);
        }
      }
    }
    return formats;
  } catch (const std::invalid_argument& e) {
    throw CommandError(std::string("process: ") + e.what(), 2);
  }
}

// The emitters' settings of the flags, checked before any work.
emit::EmitSettings emit_settings(const ProcessOptions& o) {
  emit::EmitSettings ei;
  try {
    ei.frame = emit::parse_frame(o.frame);
  } catch (const std::invalid_argument& e) {
    throw CommandError(std::string("process: --frame: ") + e.what(), 2);
  }
  try {
    ei.gltf_sampling = emit::parse_gltf_sampling(o.gltf_sampling);
  } catch (const std::invalid_argument& e) {
    throw CommandError(std::string("process: --gltf-sampling: ") + e.what(), 2);
  }
  if (o.gltf_mesh != "on" && o.gltf_mesh != "off")
    throw CommandError("process: --gltf-mesh: '" + o.gltf_mesh + "' is not on or off", 2);
  ei.gltf_mesh = o.gltf_mesh == "on";
  if (!std::isfinite(o.bvh_rate) || o.bvh_rate < 1.0 || o.bvh_rate > 10000.0)
    throw CommandError("process: --bvh-rate: must be in 1..10000 Hz", 2);
  ei.bvh_rate_hz = o.bvh_rate;
  if (!std::isfinite(o.call_start))
    throw CommandError("process: --call-start: must be a finite number of seconds", 2);
  if (!std::isfinite(o.call_scale) || !(o.call_scale > 0.0))
    throw CommandError(
        "process: --call-scale: must be finite and > 0 (got " + describe_double(o.call_scale) + ")",
        2);
  if (o.call_repeat != "once" && o.call_repeat != "loop")
    throw CommandError("process: --call-repeat: '" + o.call_repeat + "' is not once or loop", 2);
  ei.playback = {o.call_start, o.call_scale, o.call_repeat == "loop"};
  if (!o.cube.empty()) {
    const tracker::CubeModel cube = tracker::load_cube_model(o.cube);
    ei.mesh.edge_mm = cube.edge_mm;
    ei.mesh.face_ids.fill(-1);
    for (const auto& f : cube.faces) {
      int axis = 0;
      f.normal.cwiseAbs().maxCoeff(&axis);  // normals are cube axes
      ei.mesh.face_ids[static_cast<std::size_t>(2 * axis + (f.normal[axis] < 0 ? 1 : 0))] = f.id;
    }
  }
  return ei;
}

// report.json's gltf_bake: the bake error of a baked glTF, when one is
// emitted.
nlohmann::json gltf_bake_report(const emit::EmitInput& in,
                                const std::vector<emit::Format>& formats) {
  nlohmann::json extra = nlohmann::json::object();
  const bool gltf = std::any_of(formats.begin(), formats.end(), [](emit::Format f) {
    return f == emit::Format::Gltf || f == emit::Format::Glb;
  });
  if (!gltf || in.gltf_sampling.cubic()) return extra;
  emit::validate_input(in);
  const emit::BakeError b = emit::gltf_bake_error(in);
  extra["gltf_bake"] = {{"rate_hz", b.rate_hz},
                        {"samples", b.samples},
                        {"position_max_mm", b.position_max_mm},
                        {"position_rms_mm", b.position_rms_mm},
                        {"rotation_max_deg", b.rotation_max_deg}};
  return extra;
}

void run(const ProcessOptions& o) {
  const pipeline::Params params = make_params(o);
  const std::vector<emit::Format> formats = emit_formats(o);
  const emit::EmitSettings settings = emit_settings(o);
  const pipeline::Recording samples = pipeline::read_recording_csv(o.in);
  pipeline::Result result;
  try {
    result = pipeline::process(samples, params);
  } catch (const pipeline::ParamError& e) {
    fail_param(e);
  } catch (const std::invalid_argument& e) {
    throw CommandError(o.in + ": " + e.what(), 1);
  }

  const emit::EmitInput in =
      emit::input_from(result, o.name, std::filesystem::path(o.in).filename().string(), settings);
  pipeline::write_outputs(result, params, o.out, gltf_bake_report(in, formats));
  std::vector<std::filesystem::path> emitted;
  if (!formats.empty()) emitted = emit::emit_files(in, formats, o.out);

  print_summary(result, o.out);
  for (const auto& f : emitted) std::cout << "wrote " << f.string() << "\n";
}

const bool registered = register_command("process", [](CLI::App& app) {
  auto* sub = app.add_subcommand(
      "process", "clean a recorded path, reduce it to keyframes and write the results");
  auto o = std::make_shared<ProcessOptions>();
  sub->add_option("--in", o->in, "input samples CSV (header t,x,y,z[,qw,qx,qy,qz|rx,ry,rz])")
      ->required();
  sub->add_option("--out", o->out, "output directory (created if missing)")->required();
  sub->add_option("--config", o->config, "TOML file whose [pipeline] table sets parameters");
  sub->add_option("--method", o->method,
                  "auto (default: outlier gate by speed and acceleration, error bound 0.5 mm and "
                  "0.5 deg) or "
                  "paper (the paper's method: R_D speed rule, default 50 mm/s, no error bound); "
                  "sets the defaults of the other options");
  sub->add_option("--rd", o->rd, "outlier speed limit R_D in mm/s (default 3000; paper: 50)");
  sub->add_option("--rk", o->rk, "angle rule R_K in degrees (default 90)");
  sub->add_option("--section", o->sections,
                  "smoothing section START:END:DEGREE in seconds since the first sample; "
                  "repeatable; replaces the config's sections");
  sub->add_option("--section-length", o->section_length,
                  "automatic joined sections of about this many seconds when no section is "
                  "given (default 0: chosen from the data, see --auto-smoothing)");
  sub->add_option("--auto-smoothing", o->auto_smoothing,
                  "on or off: with no sections and no --section-length, choose the section "
                  "length by generalised cross-validation (default on; paper: off = no "
                  "smoothing)");
  sub->add_option("--section-degree", o->section_degree,
                  "degree of the automatic sections (default 5)");
  sub->add_option("--joint-continuity", o->joint_continuity,
                  "continuity order where sections meet, 0..3 (default 2)");
  sub->add_option("--inflection", o->inflection,
                  "inflection test: turn (default), velocity_change or literal");
  sub->add_flag("--literal-inflection", o->literal_inflection,
                "use eq. 3 exactly as printed (same as --inflection literal)");
  sub->add_option("--inflection-tolerance", o->inflection_tolerance,
                  "turns below this many degrees count as straight (default 0.001)");
  sub->add_option("--tolerance", o->tolerance,
                  "error bound in mm: add keyframes until the curve is this close to every "
                  "optimised sample (default 0.5; 0 = off; paper: 0)");
  sub->add_option("--angle-tolerance", o->angle_tolerance,
                  "angular error bound in degrees: add keyframes until the curve's orientation "
                  "is this close to every optimised sample (default 0.5; 0 = off; paper: 0)");
  sub->add_option("--breaks", o->breaks,
                  "on or off: find velocity breaks (bounces, corners, stop-and-go), cut the "
                  "smoothing there and keep split tangents (default on)");
  sub->add_option("--break-sigma", o->break_sigma,
                  "a velocity jump counts when over this many standard errors (default 8)");
  sub->add_option("--break-jump", o->break_jump, "... and over this many mm/s (default 100)");
  sub->add_option("--break-stop-speed", o->break_stop_speed,
                  "slower than this many mm/s is at rest (default 20; 0 = no stop-and-go)");
  sub->add_option("--break-stop-time", o->break_stop_time,
                  "a rest of at least this many seconds is a stop-and-go (default 0.1)");
  sub->add_flag("--world", o->world, "keep world coordinates (default: relative to the start)");
  sub->add_flag("--no-orientation-smoothing", o->no_orientation_smoothing,
                "leave orientations unsmoothed");
  sub->add_option("--emit", o->emit,
                  "also write the motion into --out as these formats, comma-separated: mrs, "
                  "lua, js, gltf, glb, bvh, json, csv (docs/emitters.md)");
  sub->add_option("--frame", o->frame,
                  "frame of the input samples: camera (x right, y down, z forward; default) or "
                  "world (+Z up, from [world_from_camera]); glTF and BVH convert it to +Y up");
  sub->add_option("--gltf-sampling", o->gltf_sampling,
                  "glTF/GLB samplers: cubic (exact curve; default) or linear:HZ (baked at HZ, "
                  "for Blender; the bake error goes into report.json)");
  sub->add_option("--gltf-mesh", o->gltf_mesh,
                  "draw the wand cube on the glTF node: on (default) or off");
  sub->add_option("--cube", o->cube,
                  "wand cube TOML (edge and tag ids of the glTF mesh; default the 50 mm cube "
                  "with ids 0..5)");
  sub->add_option("--bvh-rate", o->bvh_rate, "BVH frame rate in Hz (default 60)");
  sub->add_option("--call-start", o->call_start,
                  "mrs/Lua/JS/JSON call setting: the caller's clock time in s at which the "
                  "motion starts (default 0)");
  sub->add_option("--call-scale", o->call_scale,
                  "call setting: time scale, > 0; 2 plays twice as fast (default 1)");
  sub->add_option("--call-repeat", o->call_repeat,
                  "call setting: once (hold the end poses; default) or loop");
  sub->add_option("--name", o->name,
                  "name of the emitted method and its files NAME.<format>: letters, digits, _ "
                  "and - (default motion)");
  sub->callback([o] { run(*o); });
});

}  // namespace
}  // namespace wandrec::tools
