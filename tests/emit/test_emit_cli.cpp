// SPDX-License-Identifier: MIT
// `wandrec process --emit ... --name ...` through the built binary: the
// emitted files hold exactly the keyframes of the same pipeline run done in
// process, and bad --emit/--name values are refused before any work.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/number_format.hpp"
#include "emit/emit.hpp"
#include "emit/mrscript.hpp"
#include "helpers.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/io/csv.hpp"
#include "pipeline/process.hpp"

namespace wandrec::emit::testing {
namespace {

CommandResult wandrec_process(const std::string& args) {
  return run_command(wandrec::test::program_command("tools/wandrec") + " process " + args);
}

// A circle of radius 100 mm at 0.7 rad/s sampled at 30 Hz, 4 s.
std::string circle_csv() {
  std::string s = "t,x,y,z\n";
  for (int i = 0; i < 120; ++i) {
    const double t = i / 30.0, a = 0.7 * t;
    s += format_double(t) + "," + format_double(100 * std::cos(a) + 20) + "," +
         format_double(100 * std::sin(a)) + ",5\n";
  }
  return s;
}

TEST(EmitCli, ProcessEmitsTheKeyframesOfThePipeline) {
  const auto dir = scratch_dir("run");
  write_text(dir / "circle.csv", circle_csv());
  const auto out = dir / "out";
  const auto r = wandrec_process("--in " + shell_quote((dir / "circle.csv").string()) + " --out " +
                                 shell_quote(out.string()) +
                                 " --rd 500 --emit mrs,lua,js,gltf,json,csv --name circle_cli");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* f : {"circle_cli.mrs", "circle_cli.lua", "circle_cli.js", "circle_cli.gltf",
                        "circle_cli.json", "circle_cli.keyframes.csv", "circle_cli.curve.csv"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(out / f)) << f;
    EXPECT_NE(r.out.find(f), std::string::npos) << "not reported: " << f << "\n" << r.out;
  }
  // The same run in process.
  pipeline::Params params;
  params.rd_mm_s = 500;
  const auto want = pipeline::process(pipeline::read_recording_csv(dir / "circle.csv"), params);
  const auto s = parse_mrs(slurp(out / "circle_cli.mrs"), "circle_cli.mrs");
  EXPECT_EQ(s.method, "circle_cli");
  EXPECT_EQ(s.origin, want.origin);
  EXPECT_EQ(s.relative, want.relative);
  ASSERT_EQ(s.keyframes.size(), want.keyframes.size());
  ASSERT_GE(s.keyframes.size(), 2u);
  for (std::size_t i = 0; i < s.keyframes.size(); ++i) {
    EXPECT_EQ(s.keyframes[i].s.t, want.keyframes[i].s.t);
    EXPECT_EQ(s.keyframes[i].s.p, want.keyframes[i].s.p);
    EXPECT_EQ(s.keyframes[i].s.v, want.keyframes[i].s.v);
    EXPECT_EQ(s.keyframes[i].reason, want.keyframes[i].reason);
  }
  // The origin is the start of the recording: the first sample (120, 0, 5).
  EXPECT_NEAR((want.origin - Eigen::Vector3d(120, 0, 5)).norm(), 0.0, 1.0);
  const auto j = nlohmann::json::parse(slurp(out / "circle_cli.json"));
  EXPECT_EQ(j["keyframes"].size(), want.keyframes.size());
}

// --call-start/--call-scale/--call-repeat set the call settings of every
// script and of the JSON; bad values are refused naming the flag.
TEST(EmitCli, CallFlagsSetTheCallLine) {
  const auto dir = scratch_dir("call");
  write_text(dir / "circle.csv", circle_csv());
  const std::string base = "--in " + shell_quote((dir / "circle.csv").string()) + " --rd 500";
  const auto out = dir / "out";
  auto r = wandrec_process(base + " --out " + shell_quote(out.string()) +
                           " --emit mrs,lua,js,json --name c --call-start -3.5 --call-scale 0.25 "
                           "--call-repeat loop");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string mrs = slurp(out / "c.mrs");
  EXPECT_NE(mrs.find("\n  call start -3.5 scale 0.25 repeat loop\n"), std::string::npos) << mrs;
  const auto s = parse_mrs(mrs, "c.mrs");
  EXPECT_EQ(s.call.start, -3.5);
  EXPECT_EQ(s.call.time_scale, 0.25);
  EXPECT_TRUE(s.call.loop);
  EXPECT_NE(slurp(out / "c.lua").find("M.call = { start = -3.5, scale = 0.25, loop = true }"),
            std::string::npos);
  for (const char* js : {"c.js", "c.cjs"}) {
    EXPECT_NE(slurp(out / js).find("M.call = { start: -3.5, scale: 0.25, loop: true };"),
              std::string::npos)
        << js;
  }
  const auto j = nlohmann::json::parse(slurp(out / "c.json"));
  EXPECT_EQ(j["call"]["start"], -3.5);
  EXPECT_EQ(j["call"]["scale"], 0.25);
  EXPECT_EQ(j["call"]["loop"], true);
  // Without the flags: the defaults.
  r = wandrec_process(base + " --out " + shell_quote((dir / "plain").string()) +
                      " --emit mrs --name c");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(slurp(dir / "plain" / "c.mrs").find("\n  call start 0 scale 1 repeat once\n"),
            std::string::npos);
  for (const auto& [flag, what] : std::vector<std::pair<std::string, std::string>>{
           {"--call-scale 0", "--call-scale: must be finite and > 0 (got 0)"},
           {"--call-scale -2", "--call-scale: must be finite and > 0 (got -2)"},
           {"--call-scale inf", "--call-scale"},
           {"--call-start nan", "--call-start"},
           {"--call-repeat twice", "--call-repeat: 'twice' is not once or loop"}}) {
    r = wandrec_process(base + " --out " + shell_quote((dir / "bad").string()) + " --emit mrs " +
                        flag);
    EXPECT_EQ(r.status, 2) << flag << ": " << r.out;
    EXPECT_NE(r.out.find(what), std::string::npos) << flag << ": " << r.out;
  }
  // Not a number at all: refused by the command-line parser, naming the flag.
  r = wandrec_process(base + " --out " + shell_quote((dir / "bad").string()) +
                      " --emit mrs --call-start x");
  EXPECT_NE(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("--call-start"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));  // refused before any work
}

// NAME.curve.csv is a sample file: `wandrec process` reads it back, and the
// second run's curve follows the first's (the first run's curve is the
// ground truth here). The source in the outputs is the input's file name.
TEST(EmitCli, CurveCsvReadsBackIntoProcess) {
  const auto dir = scratch_dir("roundtrip");
  write_text(dir / "circle.csv", circle_csv());
  const auto out = dir / "out";
  auto r =
      wandrec_process("--in " + shell_quote((dir / "circle.csv").string()) + " --out " +
                      shell_quote(out.string()) + " --rd 500 --emit mrs,lua,js,json,csv --name c");
  ASSERT_EQ(r.status, 0) << r.out;
  // The source is the file name, not the path given.
  EXPECT_EQ(parse_mrs(slurp(out / "c.mrs"), "c.mrs").source, "circle.csv");
  EXPECT_EQ(nlohmann::json::parse(slurp(out / "c.json"))["source"], "circle.csv");
  EXPECT_NE(slurp(out / "c.lua").find("M.source = \"circle.csv\"\n"), std::string::npos);
  EXPECT_NE(slurp(out / "c.js").find("M.source = \"circle.csv\";\n"), std::string::npos);
  EXPECT_EQ(slurp(out / "c.keyframes.csv"), slurp(out / "keyframes.csv"));  // one layout

  const auto back = dir / "back";
  r = wandrec_process("--in " + shell_quote((out / "c.curve.csv").string()) + " --out " +
                      shell_quote(back.string()) +
                      " --rd 500 --tolerance 0.05 --emit mrs --name c");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(parse_mrs(slurp(back / "c.mrs"), "c.mrs").source, "c.curve.csv");
  const auto first = parse_mrs(slurp(out / "c.mrs"), "c.mrs");
  const auto second = parse_mrs(slurp(back / "c.mrs"), "c.mrs");
  const auto curve = pipeline::read_samples_csv(out / "c.curve.csv");
  ASSERT_EQ(curve.size(),
            1 + static_cast<std::size_t>(
                    std::ceil((first.keyframes.back().s.t - first.keyframes.front().s.t) * 100)));
  // The first run's curve is in its origin's frame; the second run read those
  // numbers as positions and put its own origin on the first of them.
  double worst = 0.0;
  for (const auto& s : curve) {
    const Eigen::Vector3d want = first.origin + pipeline::evaluate(first.keyframes, s.t).p;
    const Eigen::Vector3d got =
        first.origin + second.origin + pipeline::evaluate(second.keyframes, s.t).p;
    worst = std::max(worst, (got - want).norm());
  }
  std::printf("curve.csv read back: %zu samples, %zu -> %zu keyframes, max %.3g mm\n", curve.size(),
              first.keyframes.size(), second.keyframes.size(), worst);
  EXPECT_LT(worst, 0.1);
  EXPECT_GE(second.keyframes.size(), 2u);
}

TEST(EmitCli, BadEmitOrNameIsAUsageError) {
  const auto dir = scratch_dir("bad");
  write_text(dir / "circle.csv", circle_csv());
  const std::string base = "--in " + shell_quote((dir / "circle.csv").string()) + " --out " +
                           shell_quote((dir / "out").string()) + " --rd 500";
  auto r = wandrec_process(base + " --emit mrs,xml --name ok");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("unknown output format 'xml'"), std::string::npos) << r.out;
  r = wandrec_process(base + " --emit mrs --name ../escape");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("invalid character"), std::string::npos) << r.out;
  r = wandrec_process(base + " --emit json --name report");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("report.json"), std::string::npos) << r.out;
  for (const auto& [flag, what] : std::vector<std::pair<std::string, std::string>>{
           {"--gltf-sampling linear:0", "--gltf-sampling"},
           {"--gltf-mesh yes", "--gltf-mesh: 'yes'"},
           {"--frame up", "--frame: unknown frame 'up'"},
           {"--bvh-rate 0", "--bvh-rate"}}) {
    r = wandrec_process(base + " --emit glb,bvh " + flag);
    EXPECT_EQ(r.status, 2) << flag << ": " << r.out;
    EXPECT_NE(r.out.find(what), std::string::npos) << flag << ": " << r.out;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));  // refused before any work
}

}  // namespace
}  // namespace wandrec::emit::testing
