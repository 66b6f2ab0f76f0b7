// SPDX-License-Identifier: MIT
#pragma once
// Every setting of the motion pipeline with its default (docs/pipeline.md
// explains each). The same struct is filled from a TOML [pipeline] table
// (daemon config, `wandrec process --config`; pipeline/io/params_io.hpp) and
// from command-line flags, and is written back in full into report.json
// ("parameters"), so a result always names what made it. Plain value type.
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace wandrec::pipeline {

// A smoothing section: samples with start <= t <= end (seconds since the
// first sample) are replaced by a least-squares polynomial of `degree`.
struct Section {
  double start = 0.0;
  double end = 0.0;
  int degree = 3;
  friend bool operator==(const Section&, const Section&) = default;
};

// Which reading of eq. 3 decides an inflection (method.md, step 2).
enum class InflectionTest {
  Turn,            // (V_{i-1} x V_i) . (V_i x V_{i+1}) < 0: turn direction flips (default)
  VelocityChange,  // A_i . A_{i+1} < 0 with A_i = V_i - V_{i-1}
  Literal,         // (V_{i-1} . V_i)(V_i . V_{i+1}) < 0 as printed in the paper
};

// How the outliers are found and what the defaults are (docs/pipeline.md).
enum class Method {
  Auto,   // extrapolation gate (3 m/s, 10 m/s^2), error bound on, automatic smoothing (default)
  Paper,  // the paper's method: eq. 2 speed rule of 50 mm/s, no error bound
};

const char* to_string(Method m);
// "auto", "paper"; throws std::invalid_argument.
Method method_from_string(std::string_view s);

const char* to_string(InflectionTest t);
// "turn", "velocity_change", "literal" (also "velocity-change"); throws std::invalid_argument.
InflectionTest inflection_test_from_string(std::string_view s);

// Default-constructed: the defaults of Method::Auto; defaults_for() gives
// each method's. Only `method` selects the outlier test; the other fields
// mean the same under both methods.
struct Params {
  Method method = Method::Auto;
  double rd_mm_s = 3000.0;        // outlier speed limit R_D (eq. 2), mm/s
  double rk_deg = 90.0;           // angle rule R_K (eq. 4), degrees
  std::vector<Section> sections;  // explicit smoothing sections
  // Automatic sections when `sections` is empty and this is > 0: the whole
  // recording is covered by joined sections of about this length (s).
  double section_length_s = 0.0;
  // With no sections and no section_length: choose the length from the
  // data (generalised cross-validation, smoothing.hpp). Off = no smoothing.
  bool auto_smoothing = true;
  int section_degree = 5;          // degree of the automatic sections
  int joint_continuity = 2;        // C^k continuity where two sections meet (0..3)
  bool smooth_orientation = true;  // smooth the quaternion in the same sections
  InflectionTest inflection = InflectionTest::Turn;
  double inflection_tolerance_deg = 1e-3;  // turns below this are "straight"
  double tolerance_mm = 0.5;               // error bound, mm; 0 = off
  double angle_tolerance_deg = 0.5;        // angular error bound, degrees; 0 = off
  bool world = false;                      // keep world coordinates instead of start-relative
  // Velocity breaks (bounces, corners, stop-and-go; discontinuities.hpp):
  bool breaks = true;              // detect them, cut smoothing there, split tangents
  double break_sigma = 8.0;        // a jump must exceed this many standard errors
  double break_jump_mm_s = 100.0;  // and this size, mm/s
  double break_stop_mm_s = 20.0;   // slower than this is at rest, mm/s
  double break_stop_s = 0.1;       // a rest this long (s) is a stop-and-go
  friend bool operator==(const Params&, const Params&) = default;
};

// The defaults of a method: Auto is Params{}; Paper has rd = 50 mm/s, no
// error bound (tolerance 0, angle tolerance 0) and smooths only in the
// sections given (no automatic smoothing).
Params defaults_for(Method m);
inline Params paper_params() {
  return defaults_for(Method::Paper);
}

// Largest polynomial degree accepted in a section.
inline constexpr int kMaxDegree = 40;

// "START:END:DEGREE", e.g. "0.0:2.9:15". Throws std::invalid_argument.
Section parse_section(std::string_view text);

// What is wrong with a section ("end must be greater than start", ...), or
// "" when nothing is.
std::string section_problem(const Section& s);

// A bad parameter: `key` is its TOML name (the CLI turns it into its flag,
// "section_length" -> "--section-length"); what() is "key: message".
struct ParamError : std::invalid_argument {
  ParamError(std::string key_, const std::string& message_)
      : std::invalid_argument(key_ + ": " + message_), key(std::move(key_)), message(message_) {}
  std::string key;
  std::string message;
};

// The first parameter that is out of bounds, or nullopt. These bounds hold
// whatever the take; process() adds those that depend on its samples.
std::optional<ParamError> find_problem(const Params& p);

// Throws find_problem(p)'s error.
void validate(const Params& p);

// Shortest section length accepted, in seconds (2 sample periods at 1 kHz,
// beyond any camera); a take also needs 2 of its own sample periods.
inline constexpr double kMinSectionLength = 0.002;

}  // namespace wandrec::pipeline
