// SPDX-License-Identifier: MIT
#pragma once
// Reference parser and evaluator of the wandrec motion script language
// (.mrs, grammar in docs/mrscript.md). The daemon's receiver uses parse_mrs
// to validate uploads; the tests use it to prove that render_mrs round-trips
// exactly. An MrsScript is a plain value; the functions are stateless and
// thread-safe.
#include <Eigen/Core>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>

#include "common/input_error.hpp"
#include "emit/emit.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::emit {

struct MrsScript {
  std::string source_name;  // as given to parse_mrs (for messages)
  int version = 1;
  std::string method;  // method name
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  bool relative = true;           // frame relative (world = origin + p) or absolute
  std::string source;             // provenance text ("" when absent)
  Playback call;                  // the call statement (defaults when absent)
  pipeline::Keyframes keyframes;  // index = row number in the table
};

// Parses a whole .mrs text. Throws an InputError at the 1-based line and
// byte column ("source:line:column: message") on any
// syntax or semantic error (unknown statement, bad number, non-increasing
// times, non-unit quaternion, wrong row count, ...).
MrsScript parse_mrs(std::string_view text, std::string source_name);

// The curve at method time t (the keyframe time axis): exactly
// pipeline::evaluate of the script's keyframes. Throws std::invalid_argument
// for a NaN or infinite time or a script without keyframes.
pipeline::CurvePoint evaluate_mrs(const MrsScript& script, double t);

// Method time for caller clock time `now` according to script.call.
double mrs_method_time(const MrsScript& script, double now);

// evaluate_mrs at mrs_method_time(now): what a server playing the method shows.
pipeline::CurvePoint play_mrs(const MrsScript& script, double now);

}  // namespace wandrec::emit
