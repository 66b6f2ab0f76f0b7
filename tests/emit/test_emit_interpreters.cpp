// SPDX-License-Identifier: MIT
// The emitted Lua and JavaScript run in the real interpreters (lua5.4, node)
// and must reproduce pipeline::evaluate (positions < 1e-6 mm) at many times,
// both as evaluate(method time) and as play(caller clock time).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <tuple>
#include <vector>

#include "cases.hpp"
#include "emit/emit.hpp"
#include "helpers.hpp"
#include "pipeline/bezier.hpp"

namespace wandrec::emit::testing {
namespace {

// Arguments: pairs of module and times file. Per pair a line "==", then one
// line per probe: 10 numbers for evaluate(t), 10 for play(t):
// px py pz vx vy vz qw qx qy qz.
constexpr const char* kLuaDriver = R"(
for a = 1, #arg, 2 do
  local m = dofile(arg[a])
  print("==")
  for line in io.lines(arg[a + 1]) do
    local t = tonumber(line)
    local out = {}
    for _, pose in ipairs({ m.evaluate(t), m.play(t) }) do
      for i = 1, 3 do out[#out + 1] = string.format("%.17g", pose.p[i]) end
      for i = 1, 3 do out[#out + 1] = string.format("%.17g", pose.v[i]) end
      for _, c in ipairs({ "w", "x", "y", "z" }) do out[#out + 1] = string.format("%.17g", pose.q[c]) end
    end
    print(table.concat(out, " "))
  end
end
)";

constexpr const char* kJsDriver = R"(
const fs = require("fs");
const args = process.argv.slice(2);
const out = [];
for (let a = 0; a < args.length; a += 2) {
  const m = require(args[a]);
  out.push("==");
  for (const line of fs.readFileSync(args[a + 1], "utf8").trim().split("\n")) {
    const t = Number(line);
    const row = [];
    for (const pose of [m.evaluate(t), m.play(t)]) {
      row.push(...pose.p, ...pose.v, pose.q.w, pose.q.x, pose.q.y, pose.q.z);
    }
    out.push(row.join(" "));
  }
}
process.stdout.write(out.join("\n") + "\n");
)";

struct MaxError {
  double p = 0, v = 0, q = 0;
};

// Emits every case in `format`, runs all of them in one interpreter process
// and compares each printed pose with pipeline::evaluate of the matching
// `reference` case (the emitted case itself when empty). The probes serve
// as method times for evaluate() and as caller clock times for play() (the
// cases' call settings shift, scale and loop them).
std::vector<MaxError> run_cases(const std::vector<EmitInput>& cases, Format format,
                                const std::string& interpreter, const std::string& driver,
                                const std::vector<EmitInput>& reference = {}) {
  const auto dir = scratch_dir(to_string(format));
  std::string cmd = shell_quote(interpreter) + " " + shell_quote((dir / "driver").string());
  write_text(dir / "driver", driver);
  std::vector<std::vector<double>> probes;
  for (const auto& in : cases) {
    const auto files = emit_files(in, {format}, dir / in.name);
    EXPECT_EQ(files.size(), 1u);
    probes.push_back(probe_times(in));
    std::ostringstream times;
    times.precision(17);
    for (double t : probes.back()) times << t << "\n";
    write_text(dir / in.name / "times.txt", times.str());
    cmd += " " + shell_quote(files[0].string()) + " " +
           shell_quote((dir / in.name / "times.txt").string());
  }
  const auto r = run_command(cmd);
  EXPECT_EQ(r.status, 0) << interpreter << " failed:\n" << r.out;
  std::istringstream lines(r.out);
  std::vector<MaxError> errors(cases.size());
  std::string line;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const auto& in = reference.empty() ? cases[c] : reference[c];
    if (!std::getline(lines, line) || line != "==") {
      ADD_FAILURE() << "missing output for " << in.name << ":\n" << r.out;
      break;
    }
    const double t0 = in.keyframes.front().s.t, t1 = in.keyframes.back().s.t;
    MaxError& e = errors[c];
    for (double t : probes[c]) {
      if (!std::getline(lines, line)) {
        ADD_FAILURE() << "too few lines for " << in.name;
        break;
      }
      std::istringstream row(line);
      double x[20];
      for (double& xi : x) {
        std::string tok;
        row >> tok;
        xi = std::stod(tok);
      }
      const pipeline::CurvePoint want[2] = {
          pipeline::evaluate(in.keyframes, t),
          pipeline::evaluate(in.keyframes, method_time(in.playback, t0, t1, t))};
      for (int j = 0; j < 2; ++j) {
        const double* g = x + 10 * j;
        const auto& w = want[j];
        e.p = std::max(e.p, (Eigen::Vector3d(g[0], g[1], g[2]) - w.p).norm());
        e.v = std::max(e.v, (Eigen::Vector3d(g[3], g[4], g[5]) - w.v).norm());
        const Eigen::Vector4d gq(g[6], g[7], g[8], g[9]);
        e.q = std::max(e.q, (gq - Eigen::Vector4d(w.q.w(), w.q.x(), w.q.y(), w.q.z())).norm());
      }
    }
  }
  return errors;
}

void expect_reproduced(Format format, const std::string& interpreter, const std::string& driver) {
  const auto cases = all_cases();
  const auto errors = run_cases(cases, format, interpreter, driver);
  MaxError worst;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    EXPECT_LT(errors[c].p, 1e-6) << cases[c].name;
    EXPECT_LT(errors[c].v, 1e-6) << cases[c].name;
    EXPECT_LT(errors[c].q, 1e-12) << cases[c].name;
    worst.p = std::max(worst.p, errors[c].p);
    worst.v = std::max(worst.v, errors[c].v);
    worst.q = std::max(worst.q, errors[c].q);
  }
  std::printf("%s: %zu cases, max |dp| = %.3g mm, |dv| = %.3g mm/s, |dq| = %.3g\n",
              interpreter.c_str(), cases.size(), worst.p, worst.v, worst.q);
}

TEST(EmitInterpreters, LuaReproducesTheCurve) {
  expect_reproduced(Format::Lua, WANDREC_LUA, kLuaDriver);
}

TEST(EmitInterpreters, JavaScriptReproducesTheCurve) {
  expect_reproduced(Format::Js, WANDREC_NODE, kJsDriver);
}

// The comparison itself can fail: a script whose curve differs by 1e-3 mm
// in one keyframe is caught (guards against a driver that just echoes).
TEST(EmitInterpreters, ComparisonDetectsADifferentCurve) {
  const auto in = sine_case();
  auto shifted = in;
  shifted.keyframes[5].s.p.y() += 1e-3;
  const auto lua = run_cases({shifted}, Format::Lua, WANDREC_LUA, kLuaDriver, {in});
  const auto js = run_cases({shifted}, Format::Js, WANDREC_NODE, kJsDriver, {in});
  EXPECT_GT(lua[0].p, 5e-4);
  EXPECT_GT(js[0].p, 5e-4);
}

}  // namespace
}  // namespace wandrec::emit::testing
