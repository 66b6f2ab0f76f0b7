// SPDX-License-Identifier: MIT
// `wandrec process` end to end through the built binary: outputs, summary,
// config file with command-line precedence, and errors naming the place.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>

#include "tests/support/programs.hpp"

namespace fs = std::filesystem;

namespace {
using Outcome = wandrec::test::CommandResult;
Outcome run(const std::string& args) {
  return wandrec::test::run_command(wandrec::test::program_command("tools/wandrec") + " process " +
                                    args);
}
const fs::path work = fs::path(WANDREC_BINARY_DIR) / "tests" / "cmd_process";

fs::path write(const std::string& name, const std::string& text) {
  fs::create_directories(work);
  std::ofstream(work / name) << text;
  return work / name;
}

std::string circle_csv() {
  std::string s = "t,x,y,z,rx,ry,rz\n";
  for (int i = 0; i < 120; ++i) {
    const double t = i / 30.0, a = 0.7 * t;
    s += std::to_string(t) + "," + std::to_string(100 * std::cos(a)) + "," +
         std::to_string(100 * std::sin(a)) + ",0,0,0," + std::to_string(a) + "\n";
  }
  return s;
}

// A wand spinning 1.5 rev/s about z for 3 s at 60 Hz along a circle, as
// quaternion columns; `flip` turns one sample by half a turn about x.
std::string spin_csv(bool flip) {
  std::string s = "t,x,y,z,qw,qx,qy,qz\n";
  for (int i = 0; i <= 180; ++i) {
    const double t = i / 60.0, a = 3 * std::numbers::pi * t;
    Eigen::Quaterniond q(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()));
    if (flip && i == 90) q = q * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX());
    char row[256];
    std::snprintf(row, sizeof row, "%.17g,%.17g,%.17g,0,%.17g,%.17g,%.17g,%.17g\n", t,
                  100 * std::cos(0.5 * t), 100 * std::sin(0.5 * t), q.w(), q.x(), q.y(), q.z());
    s += row;
  }
  return s;
}

nlohmann::json report(const fs::path& dir) {
  std::ifstream in(dir / "report.json");
  return nlohmann::json::parse(in);
}
}  // namespace

TEST(CmdProcess, WritesOutputsAndPrintsASummary) {
  const fs::path in = write("circle.csv", circle_csv());
  const fs::path out = work / "out1";
  fs::remove_all(out);
  const Outcome r = run("--in " + in.string() + " --out " + out.string() +
                        " --rd 500 --rk 45 --section 0:3.9:5 --tolerance 0 --angle-tolerance 0");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("points 120, outliers removed 0, kept 120, keyframes"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("error vs input"), std::string::npos) << r.out;
  for (const char* f : {"optimized.csv", "keyframes.csv", "reproduced.csv", "report.json"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  const nlohmann::json j = report(out);
  EXPECT_EQ(j["parameters"]["rd"], 500.0);
  EXPECT_EQ(j["parameters"]["rk"], 45.0);
  EXPECT_EQ(j["parameters"]["sections"][0]["degree"], 5);
  // 0.7 rad/s * 3.97 s = 159 degrees of turn, R_K = 45: 3 angle keyframes
  // (with no error bound to drop those it does not need).
  EXPECT_EQ(j["keyframe_reasons"]["angle"], 3);
}

TEST(CmdProcess, ConfigFileWithFlagsWinning) {
  const fs::path in = write("circle.csv", circle_csv());
  const fs::path cfg = write("cfg.toml",
                             "[pipeline]\nrd = 400\nrk = 30\ntolerance = 0.5\n"
                             "sections = [\"0:1:3\"]\n[other]\nkey = 1\n");
  const fs::path out = work / "out2";
  const Outcome r = run("--in " + in.string() + " --out " + out.string() + " --config " +
                        cfg.string() + " --rk 60 --world");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = report(out);
  EXPECT_EQ(j["parameters"]["rd"], 400.0);  // from the file
  EXPECT_EQ(j["parameters"]["rk"], 60.0);   // flag wins
  EXPECT_EQ(j["parameters"]["tolerance"], 0.5);
  EXPECT_EQ(j["parameters"]["world"], true);
  EXPECT_EQ(j["relative"], false);
  EXPECT_LE(j["error_vs_optimized_mm"]["max"].get<double>(), 0.5);
}

TEST(CmdProcess, MethodSetsTheDefaultsFlagsAndFileKeysWin) {
  const fs::path in = write("circle.csv", circle_csv());
  const fs::path out = work / "out-method";
  Outcome r = run("--in " + in.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.out;
  nlohmann::json j = report(out);
  EXPECT_EQ(j["parameters"]["method"], "auto");
  EXPECT_EQ(j["parameters"]["rd"], 3000.0);
  EXPECT_EQ(j["parameters"]["tolerance"], 0.5);
  EXPECT_LE(j["error_vs_optimized_mm"]["max"].get<double>(), 0.5 + 1e-9);
  r = run("--in " + in.string() + " --out " + out.string() + " --method paper");
  ASSERT_EQ(r.status, 0) << r.out;
  j = report(out);
  EXPECT_EQ(j["parameters"]["method"], "paper");
  EXPECT_EQ(j["parameters"]["rd"], 50.0);
  EXPECT_EQ(j["parameters"]["tolerance"], 0.0);
  EXPECT_EQ(j["parameters"]["angle_tolerance_deg"], 0.0);
  // The file's method gives the defaults; --method overrides it, and the
  // file's own keys still win over either method's defaults.
  const fs::path cfg = write("paper.toml", "[pipeline]\nmethod = \"paper\"\nrk = 45\n");
  r = run("--in " + in.string() + " --out " + out.string() + " --config " + cfg.string());
  ASSERT_EQ(r.status, 0) << r.out;
  j = report(out);
  EXPECT_EQ(j["parameters"]["method"], "paper");
  EXPECT_EQ(j["parameters"]["rd"], 50.0);
  r = run("--in " + in.string() + " --out " + out.string() + " --config " + cfg.string() +
          " --method auto");
  ASSERT_EQ(r.status, 0) << r.out;
  j = report(out);
  EXPECT_EQ(j["parameters"]["method"], "auto");
  EXPECT_EQ(j["parameters"]["rd"], 3000.0);
  EXPECT_EQ(j["parameters"]["rk"], 45.0);
  r = run("--in " + in.string() + " --out " + out.string() + " --method fast");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("process: --method: expected auto or paper, got 'fast'"), std::string::npos)
      << r.out;
}

TEST(CmdProcess, ErrorsNameTheirPlace) {
  const fs::path bad = write("bad.csv", "t,x,y,z\n0,0,0,0\n0.1,1,oops,0\n");
  Outcome r = run("--in " + bad.string() + " --out " + (work / "o").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("bad.csv:3:7: column 'y'"), std::string::npos) << r.out;

  const fs::path cfg = write("badcfg.toml", "[pipeline]\nrk = 90\nrdd = 1\n");
  r = run("--in " + bad.string() + " --out " + (work / "o").string() + " --config " + cfg.string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.out.find("badcfg.toml:3:1: pipeline.rdd"), std::string::npos) << r.out;

  const fs::path in = write("circle.csv", circle_csv());
  r = run("--in " + in.string() + " --out " + (work / "o").string() + " --section 0:2");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("section '0:2'"), std::string::npos) << r.out;
  r = run("--in " + in.string() + " --out " + (work / "o").string() + " --rd -5");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("process: --rd: must be a finite number > 0 mm/s (got -5)"),
            std::string::npos)
      << r.out;
  r = run("--in " + in.string() + " --out " + (work / "o").string() + " --rd nan");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("process: --rd: must be a finite number > 0 mm/s (got nan)"),
            std::string::npos)
      << r.out;
  // A length far below any sample period is refused before reading, one
  // below this take's 2 periods after.
  r = run("--in " + in.string() + " --out " + (work / "o").string() + " --section-length 1e-9");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("process: --section-length: must be 0 (automatic, see auto_smoothing) or a "
                       "length of at least"),
            std::string::npos)
      << r.out;
  r = run("--in " + in.string() + " --out " + (work / "o").string() + " --section-length 0.05");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("process: --section-length: must span at least 2 sample periods"),
            std::string::npos)
      << r.out;
  r = run("--in " + in.string() + " --out " + (work / "o").string() + " --angle-tolerance 200");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("process: --angle-tolerance: must be in [0, 180)"), std::string::npos)
      << r.out;
  r = run("--in " + in.string() + " --out " + (work / "o").string() + " --breaks maybe");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("--breaks: expected on or off"), std::string::npos) << r.out;
  r = run("--in " + in.string() + " --out " + (work / "o").string() + " --break-sigma 0");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.out.find("process: --break-sigma: must be a finite number > 0"), std::string::npos)
      << r.out;
}

TEST(CmdProcess, SpinPrintsAndReportsTheOrientationErrors) {
  const fs::path in = write("spin.csv", spin_csv(false));
  const fs::path out = work / "spin";
  Outcome r = run("--in " + in.string() + " --out " + out.string() +
                  " --rd 2000 --section-length 1 --tolerance 0.5 --angle-tolerance 0.5");
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json j = report(out);
  const nlohmann::json& vo = j["orientation_error_vs_optimized_deg"];
  const nlohmann::json& vi = j["orientation_error_vs_input_deg"];
  EXPECT_LE(vo["max"].get<double>(), 0.5 + 1e-9);  // the angle bound
  EXPECT_GT(vo["max"].get<double>(), 0.0);
  EXPECT_EQ(vi["count"], 181);
  EXPECT_EQ(j["parameters"]["angle_tolerance_deg"], 0.5);
  // 1620 degrees of spin: at least 17 quarter turns between keyframes.
  EXPECT_GE(j["keyframe_reasons"]["rotation"].get<int>() +
                j["keyframe_reasons"]["error_bound"].get<int>(),
            17);
  EXPECT_TRUE(j["warnings"].empty()) << j["warnings"].dump();
  // The summary prints the same numbers as the report.
  const std::string key = "orientation error vs optimized: rms ";
  const std::size_t at = r.out.find(key);
  ASSERT_NE(at, std::string::npos) << r.out;
  EXPECT_DOUBLE_EQ(std::stod(r.out.substr(at + key.size())), vo["rms"].get<double>());
  const std::size_t at_max = r.out.find(" deg, max ", at);
  ASSERT_NE(at_max, std::string::npos) << r.out;
  EXPECT_DOUBLE_EQ(std::stod(r.out.substr(at_max + 10)), vo["max"].get<double>());
  EXPECT_NE(r.out.find("; vs input: rms "), std::string::npos) << r.out;

  // One sample flipped by half a turn: warned on stderr and in the report.
  const fs::path flipped = write("spin_flip.csv", spin_csv(true));
  r = run("--in " + flipped.string() + " --out " + out.string() + " --rd 2000");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("warning: orientation turns 180 deg between two samples at t = 1.5 s"),
            std::string::npos)
      << r.out;
  // The automatic smoothing leaves the orientations around the flip as
  // recorded, and says so.
  const nlohmann::json warnings = report(out)["warnings"];
  ASSERT_EQ(warnings.size(), 2u) << warnings.dump();
  EXPECT_NE(warnings[1].get<std::string>().find("orientation turns too fast to smooth"),
            std::string::npos)
      << warnings.dump();
  r = run("--in " + flipped.string() + " --out " + out.string() +
          " --rd 2000 --auto-smoothing off");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(report(out)["warnings"].size(), 1u) << report(out)["warnings"].dump();
}
