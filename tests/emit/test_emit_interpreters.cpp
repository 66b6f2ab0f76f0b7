// The emitted Lua and JavaScript run in the real interpreters (lua5.4, node)
// and must reproduce pipeline::evaluate (positions < 1e-6 mm) at many times,
// both as evaluate(method time) and as play(caller clock time).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "cases.hpp"
#include "emit/emit.hpp"
#include "helpers.hpp"
#include "pipeline/bezier.hpp"

namespace wandrec::emit::testing {
namespace {

// One line per probe: 10 numbers for evaluate(t), 10 for play(t):
// px py pz vx vy vz qw qx qy qz.
constexpr const char* kLuaDriver = R"(
local m = dofile(arg[1])
for line in io.lines(arg[2]) do
  local t = tonumber(line)
  local out = {}
  for _, pose in ipairs({ m.evaluate(t), m.play(t) }) do
    for i = 1, 3 do out[#out + 1] = string.format("%.17g", pose.p[i]) end
    for i = 1, 3 do out[#out + 1] = string.format("%.17g", pose.v[i]) end
    for _, c in ipairs({ "w", "x", "y", "z" }) do out[#out + 1] = string.format("%.17g", pose.q[c]) end
  end
  print(table.concat(out, " "))
end
)";

constexpr const char* kJsDriver = R"(
const m = require(process.argv[2]);
const lines = require("fs").readFileSync(process.argv[3], "utf8").trim().split("\n");
const out = [];
for (const line of lines) {
  const t = Number(line);
  const row = [];
  for (const pose of [m.evaluate(t), m.play(t)]) {
    row.push(...pose.p, ...pose.v, pose.q.w, pose.q.x, pose.q.y, pose.q.z);
  }
  out.push(row.join(" "));
}
process.stdout.write(out.join("\n") + "\n");
)";

struct MaxError {
  double p = 0, v = 0, q = 0;
};

// Runs `interpreter driver module times` and compares every line.
MaxError compare(const EmitInput& in, const std::string& interpreter, const std::string& driver,
                 const std::filesystem::path& module, const std::filesystem::path& dir) {
  // The probes serve as method times for evaluate() and as caller clock
  // times for play() (the cases' call settings shift, scale and loop them).
  const auto ts = probe_times(in);
  std::ostringstream times;
  times.precision(17);
  for (double t : ts) times << t << "\n";
  write_text(dir / "times.txt", times.str());
  write_text(dir / "driver", driver);
  const auto r =
      run_command(shell_quote(interpreter) + " " + shell_quote((dir / "driver").string()) + " " +
                  shell_quote(module.string()) + " " + shell_quote((dir / "times.txt").string()));
  EXPECT_EQ(r.status, 0) << interpreter << " failed:\n" << r.out;
  std::istringstream lines(r.out);
  MaxError e;
  std::size_t n = 0;
  for (std::string line; std::getline(lines, line) && n < ts.size(); ++n) {
    std::istringstream row(line);
    double x[20];
    for (double& xi : x) {
      std::string tok;
      row >> tok;
      xi = std::stod(tok);
    }
    const double t = ts[n];
    const double tau =
        method_time(in.playback, in.keyframes.front().s.t, in.keyframes.back().s.t, t);
    const pipeline::CurvePoint want[2] = {pipeline::evaluate(in.keyframes, t),
                                          pipeline::evaluate(in.keyframes, tau)};
    for (int j = 0; j < 2; ++j) {
      const double* g = x + 10 * j;
      const auto& c = want[j];
      e.p = std::max(e.p, (Eigen::Vector3d(g[0], g[1], g[2]) - c.p).norm());
      e.v = std::max(e.v, (Eigen::Vector3d(g[3], g[4], g[5]) - c.v).norm());
      const Eigen::Vector4d gq(g[6], g[7], g[8], g[9]);
      const Eigen::Vector4d wq(c.q.w(), c.q.x(), c.q.y(), c.q.z());
      e.q = std::max(e.q, (gq - wq).norm());
    }
  }
  EXPECT_EQ(n, ts.size()) << "interpreter printed too few lines:\n" << r.out;
  return e;
}

TEST(EmitInterpreters, LuaReproducesTheCurve) {
  MaxError worst;
  for (const auto& in : all_cases()) {
    const auto dir = scratch_dir(in.name);
    const auto files = emit_files(in, {Format::Lua}, dir);
    ASSERT_EQ(files.size(), 1u);
    const auto e = compare(in, WANDREC_LUA, kLuaDriver, files[0], dir);
    EXPECT_LT(e.p, 1e-6) << in.name;
    EXPECT_LT(e.v, 1e-6) << in.name;
    EXPECT_LT(e.q, 1e-12) << in.name;
    worst.p = std::max(worst.p, e.p);
    worst.v = std::max(worst.v, e.v);
    worst.q = std::max(worst.q, e.q);
  }
  std::printf("lua5.4 max |dp| = %.3g mm, |dv| = %.3g mm/s, |dq| = %.3g\n", worst.p, worst.v,
              worst.q);
}

TEST(EmitInterpreters, JavaScriptReproducesTheCurve) {
  MaxError worst;
  for (const auto& in : all_cases()) {
    const auto dir = scratch_dir(in.name);
    const auto files = emit_files(in, {Format::Js}, dir);
    ASSERT_EQ(files.size(), 1u);
    const auto e = compare(in, WANDREC_NODE, kJsDriver, files[0], dir);
    EXPECT_LT(e.p, 1e-6) << in.name;
    EXPECT_LT(e.v, 1e-6) << in.name;
    EXPECT_LT(e.q, 1e-12) << in.name;
    worst.p = std::max(worst.p, e.p);
    worst.v = std::max(worst.v, e.v);
    worst.q = std::max(worst.q, e.q);
  }
  std::printf("node max |dp| = %.3g mm, |dv| = %.3g mm/s, |dq| = %.3g\n", worst.p, worst.v,
              worst.q);
}

// The comparison itself can fail: a curve that differs by 1e-3 mm in one
// keyframe is caught (guards against a driver that just echoes).
TEST(EmitInterpreters, ComparisonDetectsADifferentCurve) {
  auto in = sine_case();
  const auto dir = scratch_dir(in.name);
  auto shifted = in;
  shifted.keyframes[5].s.p.y() += 1e-3;
  const auto files = emit_files(shifted, {Format::Lua, Format::Js}, dir);
  const auto lua = compare(in, WANDREC_LUA, kLuaDriver, files[0], dir);
  const auto js = compare(in, WANDREC_NODE, kJsDriver, files[1], dir);
  EXPECT_GT(lua.p, 5e-4);
  EXPECT_GT(js.p, 5e-4);
}

}  // namespace
}  // namespace wandrec::emit::testing
