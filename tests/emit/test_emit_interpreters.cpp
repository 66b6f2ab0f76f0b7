// SPDX-License-Identifier: MIT
// The emitted Lua and JavaScript run in the real interpreters (lua5.4, node)
// and must reproduce pipeline::evaluate (positions < 1e-6 mm) at many times,
// both as evaluate(method time) and as play(caller clock time); the JS both
// as an ES module (NAME.js: static import and import() in a "type": "module"
// project) and as CommonJS (NAME.cjs: require and import()). NaN and
// infinite times throw in both languages, as in evaluate_mrs.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <tuple>
#include <vector>

#include "cases.hpp"
#include "emit/emit.hpp"
#include "emit/mrscript.hpp"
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

// CommonJS: require() of each NAME.cjs.
constexpr const char* kCjsDriver = R"(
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

// ES module: import() of each NAME.js (in a "type": "module" directory), its
// named exports.
constexpr const char* kEsmDriver = R"(
import fs from "node:fs";
import { pathToFileURL } from "node:url";
const args = process.argv.slice(2);
const out = [];
for (let a = 0; a < args.length; a += 2) {
  const { evaluate, play } = await import(pathToFileURL(args[a]).href);
  out.push("==");
  for (const line of fs.readFileSync(args[a + 1], "utf8").trim().split("\n")) {
    const t = Number(line);
    const row = [];
    for (const pose of [evaluate(t), play(t)]) {
      row.push(...pose.p, ...pose.v, pose.q.w, pose.q.x, pose.q.y, pose.q.z);
    }
    out.push(row.join(" "));
  }
}
process.stdout.write(out.join("\n") + "\n");
)";

struct Runner {
  std::string interpreter;
  std::string driver;
  std::string driver_file;  // its name (the extension picks node's module kind)
  std::size_t file = 0;     // which of the format's files to run
};

Runner lua_runner() {
  return {WANDREC_LUA, kLuaDriver, "driver.lua", 0};
}
Runner cjs_runner() {
  return {WANDREC_NODE, kCjsDriver, "driver.cjs", 1};
}
Runner esm_runner() {
  return {WANDREC_NODE, kEsmDriver, "driver.mjs", 0};
}

struct MaxError {
  double p = 0, v = 0, q = 0;
};

// Emits every case in `format`, runs all of them in one interpreter process
// and compares each printed pose with pipeline::evaluate of the matching
// `reference` case (the emitted case itself when empty). The probes serve
// as method times for evaluate() and as caller clock times for play() (the
// cases' call settings shift, scale and loop them).
std::vector<MaxError> run_cases(const std::vector<EmitInput>& cases, Format format,
                                const Runner& run, const std::vector<EmitInput>& reference = {}) {
  const auto dir = scratch_dir(to_string(format));
  // A "type": "module" project, as an ES module user has (NAME.cjs stays
  // CommonJS by its extension).
  write_text(dir / "package.json", "{\"type\": \"module\"}\n");
  std::string cmd =
      shell_quote(run.interpreter) + " " + shell_quote((dir / run.driver_file).string());
  write_text(dir / run.driver_file, run.driver);
  std::vector<std::vector<double>> probes;
  for (const auto& in : cases) {
    const auto files = emit_files(in, {format}, dir / in.name);
    EXPECT_GT(files.size(), run.file);
    probes.push_back(probe_times(in));
    std::ostringstream times;
    times.precision(17);
    for (double t : probes.back()) times << t << "\n";
    write_text(dir / in.name / "times.txt", times.str());
    cmd += " " + shell_quote(files.at(run.file).string()) + " " +
           shell_quote((dir / in.name / "times.txt").string());
  }
  const auto r = run_command(cmd);
  EXPECT_EQ(r.status, 0) << run.interpreter << " failed:\n" << r.out;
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

void expect_reproduced(Format format, const Runner& run) {
  const auto cases = all_cases();
  const auto errors = run_cases(cases, format, run);
  MaxError worst;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    EXPECT_LT(errors[c].p, 1e-6) << cases[c].name;
    EXPECT_LT(errors[c].v, 1e-6) << cases[c].name;
    EXPECT_LT(errors[c].q, 1e-12) << cases[c].name;
    worst.p = std::max(worst.p, errors[c].p);
    worst.v = std::max(worst.v, errors[c].v);
    worst.q = std::max(worst.q, errors[c].q);
  }
  std::printf("%s %s: %zu cases, max |dp| = %.3g mm, |dv| = %.3g mm/s, |dq| = %.3g\n",
              run.interpreter.c_str(), run.driver_file.c_str(), cases.size(), worst.p, worst.v,
              worst.q);
}

TEST(EmitInterpreters, LuaReproducesTheCurve) {
  expect_reproduced(Format::Lua, lua_runner());
}

TEST(EmitInterpreters, JavaScriptCommonJsReproducesTheCurve) {
  expect_reproduced(Format::Js, cjs_runner());
}

TEST(EmitInterpreters, JavaScriptEsModuleReproducesTheCurve) {
  expect_reproduced(Format::Js, esm_runner());
}

// The comparison itself can fail: a script whose curve differs by 1e-3 mm
// in one keyframe is caught (guards against a driver that just echoes).
TEST(EmitInterpreters, ComparisonDetectsADifferentCurve) {
  const auto in = sine_case();
  auto shifted = in;
  shifted.keyframes[5].s.p.y() += 1e-3;
  const auto lua = run_cases({shifted}, Format::Lua, lua_runner(), {in});
  const auto cjs = run_cases({shifted}, Format::Js, cjs_runner(), {in});
  const auto esm = run_cases({shifted}, Format::Js, esm_runner(), {in});
  EXPECT_GT(lua[0].p, 5e-4);
  EXPECT_GT(cjs[0].p, 5e-4);
  EXPECT_GT(esm[0].p, 5e-4);
}

// The module forms a user meets: in a "type": "module" project a static
// `import` of NAME.js (default and named exports) and `import()` of it, and
// `require` of NAME.cjs from CommonJS (in the same project through
// createRequire, and in a project without "type"); `import()` of NAME.cjs
// gives module.exports as the default. Each prints evaluate at 1.7 s.
TEST(EmitInterpreters, JavaScriptLoadsAsEsModuleAndCommonJs) {
  const auto in = sine_case();
  const auto dir = scratch_dir("modules");
  const auto esm = dir / "esm-project";
  const auto cjs = dir / "cjs-project";
  emit_files(in, {Format::Js}, esm);
  emit_files(in, {Format::Js}, cjs);
  write_text(esm / "package.json", "{\"type\": \"module\"}\n");
  write_text(cjs / "package.json", "{}\n");
  const std::string n = in.name;
  write_text(
      esm / "main.js",
      "import m, { evaluate, name } from \"./" + n +
          ".js\";\n"
          "import { createRequire } from \"node:module\";\n"
          "const d = await import(\"./" +
          n +
          ".js\");\n"
          "const c = createRequire(import.meta.url)(\"./" +
          n +
          ".cjs\");\n"
          "const ci = await import(\"./" +
          n +
          ".cjs\");\n"
          "for (const p of [m.evaluate(1.7), evaluate(1.7), d.evaluate(1.7),\n"
          "                 d.default.evaluate(1.7), c.evaluate(1.7), ci.default.evaluate(1.7)])\n"
          "  console.log(p.p.join(\" \"));\n"
          "console.log(name, m.name, typeof globalThis.wandrecMotions);\n");
  write_text(cjs / "main.js",
             "const m = require(\"./" + n +
                 ".cjs\");\n"
                 "console.log(m.evaluate(1.7).p.join(\" \"));\n"
                 "import(\"./" +
                 n +
                 ".cjs\").then((d) => {\n"
                 "  console.log(d.default.evaluate(1.7).p.join(\" \"));\n"
                 "  console.log(m.name, d.default.name, typeof globalThis.wandrecMotions);\n"
                 "});\n");
  const auto want = pipeline::evaluate(in.keyframes, 1.7).p;
  auto check = [&](const std::filesystem::path& project, int poses) {
    const auto r = run_command("cd " + shell_quote(project.string()) + " && " +
                               shell_quote(WANDREC_NODE) + " main.js");
    ASSERT_EQ(r.status, 0) << project << ":\n" << r.out;
    std::istringstream lines(r.out);
    for (int i = 0; i < poses; ++i) {
      Eigen::Vector3d p;
      ASSERT_TRUE(lines >> p.x() >> p.y() >> p.z()) << project << " pose " << i << ":\n" << r.out;
      EXPECT_EQ(p, want) << project << " pose " << i;
    }
    std::string a, b, global;
    lines >> a >> b >> global;
    EXPECT_EQ(a, n);
    EXPECT_EQ(b, n);
    EXPECT_EQ(global, "undefined");  // a module, not a global
  };
  check(esm, 6);
  check(cjs, 2);
}

// evaluate(NaN), evaluate(+-Infinity), and play() of them throw in Lua and
// JS (ES module and CommonJS), as evaluate_mrs throws; a finite time does not.
TEST(EmitInterpreters, NonFiniteTimesThrow) {
  const auto in = sine_case();
  const auto dir = scratch_dir("nonfinite");
  write_text(dir / "package.json", "{\"type\": \"module\"}\n");
  emit_files(in, {Format::Lua, Format::Js}, dir);
  const std::string n = in.name;
  write_text(dir / "probe.lua",
             "local m = dofile(arg[1])\n"
             "local out = {}\n"
             "for _, f in ipairs({ m.evaluate, m.play }) do\n"
             "  for _, t in ipairs({ 0.0 / 0.0, math.huge, -math.huge, 1.7 }) do\n"
             "    local ok, err = pcall(f, t)\n"
             "    out[#out + 1] = ok and \"ok\" or (tostring(err):find(\"not a finite number\", 1, "
             "true) and \"threw\" or \"other\")\n"
             "  end\n"
             "end\n"
             "print(table.concat(out, \" \"))\n");
  const std::string js_probe =
      "const out = [];\n"
      "for (const f of [m.evaluate, m.play]) {\n"
      "  for (const t of [NaN, Infinity, -Infinity, 1.7]) {\n"
      "    try { f(t); out.push(\"ok\"); }\n"
      "    catch (e) { out.push(e instanceof RangeError ? \"threw\" : \"other\"); }\n"
      "  }\n"
      "}\n"
      "console.log(out.join(\" \"));\n";
  write_text(dir / "probe.mjs", "import m from \"./" + n + ".js\";\n" + js_probe);
  write_text(dir / "probe.cjs", "const m = require(\"./" + n + ".cjs\");\n" + js_probe);
  const std::string want = "threw threw threw ok threw threw threw ok\n";
  auto r = run_command(shell_quote(WANDREC_LUA) + " " + shell_quote((dir / "probe.lua").string()) +
                       " " + shell_quote((dir / (n + ".lua")).string()));
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out, want) << "lua";
  for (const char* probe : {"probe.mjs", "probe.cjs"}) {
    r = run_command(shell_quote(WANDREC_NODE) + " " + shell_quote((dir / probe).string()));
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_EQ(r.out, want) << probe;
  }
  // The C++ reference evaluator of .mrs throws the same way.
  const auto s = parse_mrs(render_mrs(in), "x.mrs");
  for (double t : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    EXPECT_THROW(evaluate_mrs(s, t), std::invalid_argument) << t;
    EXPECT_THROW(play_mrs(s, t), std::invalid_argument) << t;
  }
  EXPECT_NO_THROW(evaluate_mrs(s, 1.7));
}

}  // namespace
}  // namespace wandrec::emit::testing
