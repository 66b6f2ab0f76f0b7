// SPDX-License-Identifier: MIT
// `wandrec inspect` through the built binary on the files one
// `wandrec process` run emits: the summary against report.json and
// reproduced.csv (the pipeline's own record of the take), the poses of
// --at against reproduced.csv's rows and across the formats, the recording
// frame of a world-frame take, and hostile files refused with exit 2 at
// their place.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/number_format.hpp"
#include "helpers.hpp"
#include "pipeline/io/csv.hpp"

namespace wandrec::emit::testing {
namespace {

namespace fs = std::filesystem;

CommandResult wandrec(const std::string& args) {
  return run_command(wandrec::test::program_command("tools/wandrec") + " " + args);
}

// A circle of radius 100 mm at 0.7 rad/s rising 30 mm/s and turning about
// y, sampled at 30 Hz for 4 s.
std::string take_csv() {
  std::string s = "t,x,y,z,qw,qx,qy,qz\n";
  for (int i = 0; i < 120; ++i) {
    const double t = i / 30.0, a = 0.7 * t;
    s += format_double(t) + "," + format_double(100 * std::cos(a) + 20) + "," +
         format_double(100 * std::sin(a)) + "," + format_double(5 + 30 * t) + "," +
         format_double(std::cos(a / 4)) + ",0," + format_double(std::sin(a / 4)) + ",0\n";
  }
  return s;
}

struct Pose {
  double t = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

struct Inspected {
  std::map<std::string, std::string> keys;  // the summary
  std::vector<Pose> poses;
};

std::vector<double> numbers(const std::string& s) {
  std::istringstream in(s);
  std::vector<double> v;
  double x;
  while (in >> x) v.push_back(x);
  return v;
}

Eigen::Vector3d vec3_of(const std::string& s) {
  const auto v = numbers(s);
  EXPECT_EQ(v.size(), 3u) << s;
  return v.size() == 3 ? Eigen::Vector3d(v[0], v[1], v[2]) : Eigen::Vector3d::Zero();
}

// Runs inspect (which must succeed) and parses its "key: value" lines.
Inspected inspect(const fs::path& file, const std::vector<double>& at,
                  const std::string& extra = "") {
  std::string args = "inspect " + shell_quote(file.string()) + extra;
  for (double t : at) args += " --at " + format_double(t);
  const CommandResult r = wandrec(args);
  EXPECT_EQ(r.status, 0) << args << "\n" << r.out;
  Inspected o;
  std::istringstream lines(r.out);
  std::string line;
  while (std::getline(lines, line)) {
    const std::size_t colon = line.find(": ");
    if (colon == std::string::npos) {
      ADD_FAILURE() << "not a key: value line: " << line;
      continue;
    }
    const std::string key = line.substr(0, colon), value = line.substr(colon + 2);
    if (key == "at_s") {
      o.poses.push_back(Pose{.t = std::stod(value)});
    } else if (key == "position_mm") {
      o.poses.back().p = vec3_of(value);
    } else if (key == "orientation_wxyz") {
      const auto q = numbers(value);
      EXPECT_EQ(q.size(), 4u);
      o.poses.back().q = Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
    } else {
      EXPECT_EQ(o.keys.count(key), 0u) << key;
      o.keys[key] = value;
    }
  }
  EXPECT_EQ(o.poses.size(), at.size()) << r.out;
  return o;
}

double num(const Inspected& i, const std::string& key) {
  const auto it = i.keys.find(key);
  EXPECT_NE(it, i.keys.end()) << key;
  return it == i.keys.end() ? NAN : std::stod(it->second);
}

// Each test emits the take into its own scratch directory (ctest runs the
// tests of this file as separate processes, in parallel).
class InspectTake : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = scratch_dir("take");
    write_text(dir_ / "take.csv", take_csv());
    const std::string in = " --in " + shell_quote((dir_ / "take.csv").string()) + " --rd 500";
    for (const auto& [sub, flags] : std::vector<std::pair<std::string, std::string>>{
             {"cam", " --emit mrs,gltf,glb,json,bvh --name c"},
             {"lin", " --emit glb --gltf-sampling linear:60 --name c"},
             {"world", " --emit mrs,gltf,bvh,json --frame world --name c"}}) {
      std::string args = "process" + in;
      args += " --out " + shell_quote((dir_ / sub).string());
      args += flags;
      const CommandResult r = wandrec(args);
      ASSERT_EQ(r.status, 0) << r.out;
    }
  }
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

TEST_F(InspectTake, SummaryMatchesReportAndReproduced) {
  const auto report = nlohmann::json::parse(slurp(dir() / "cam" / "report.json"));
  const double duration = report["duration_s"];
  const std::size_t keyframes = report["keyframes"];
  const Eigen::Vector3d origin(report["origin_mm"][0], report["origin_mm"][1],
                               report["origin_mm"][2]);
  // The reproduced curve at the kept samples, placed at the origin.
  Eigen::AlignedBox3d reproduced;
  for (const auto& s : pipeline::read_samples_csv(dir() / "cam" / "reproduced.csv"))
    reproduced.extend(origin + s.p);
  ASSERT_GE(keyframes, 3u);
  for (const char* f : {"c.mrs", "c.json", "c.gltf", "c.glb", "c.bvh"}) {
    const Inspected i = inspect(dir() / "cam" / f, {});
    const std::string ext = fs::path(f).extension().string().substr(1);
    EXPECT_EQ(i.keys.at("format"), ext);
    EXPECT_EQ(i.keys.at("name"), "c") << f;
    EXPECT_EQ(num(i, "start_s"), 0.0) << f;
    // glTF keeps times in float32: half a unit in the last place at 4 s.
    const double tol = ext == "gltf" || ext == "glb" ? std::ldexp(1.0, -22) : 0.0;
    // Positions: float32 metres in glTF, six decimals of metres in BVH.
    const double ptol = ext == "bvh" ? 5e-4 : tol > 0 ? 1e-4 : 1e-9;
    if (ext == "json") {
      EXPECT_EQ(i.keys.at("frame"), "camera (stated in the file)");
      EXPECT_EQ(i.keys.at("axes"), "camera frame, x right, y down, z forward, right-handed");
    }
    if (ext == "bvh") {
      EXPECT_EQ(num(i, "samples"), std::floor(duration * 60 + 1e-9) + 1) << f;
      EXPECT_NEAR(num(i, "duration_s"), std::floor(duration * 60 + 1e-9) / 60, 1e-12);
      EXPECT_EQ(i.keys.at("frame"), "camera (not stated in the file; --frame)");
    } else {
      EXPECT_EQ(num(i, "keyframes"), static_cast<double>(keyframes)) << f;
      EXPECT_NEAR(num(i, "duration_s"), duration, tol) << f;
    }
    const Eigen::Vector3d lo = vec3_of(i.keys.at("bounds_min_mm"));
    const Eigen::Vector3d hi = vec3_of(i.keys.at("bounds_max_mm"));
    for (int c = 0; c < 3; ++c) {
      // The exact box holds every reproduced sample and passes the
      // extremes of the samples (30 Hz) by at most a*dt^2/8 < 0.05 mm.
      EXPECT_LE(lo[c], reproduced.min()[c] + ptol) << f << " axis " << c;
      EXPECT_GE(lo[c], reproduced.min()[c] - 0.05) << f << " axis " << c;
      EXPECT_GE(hi[c], reproduced.max()[c] - ptol) << f << " axis " << c;
      EXPECT_LE(hi[c], reproduced.max()[c] + 0.05) << f << " axis " << c;
    }
  }
  const Inspected lin = inspect(dir() / "lin" / "c.glb", {});
  const auto lin_report = nlohmann::json::parse(slurp(dir() / "lin" / "report.json"));
  EXPECT_EQ(num(lin, "samples"), lin_report["gltf_bake"]["samples"].get<double>());
  EXPECT_EQ(lin.keys.at("interpolation"), "translation LINEAR, rotation LINEAR");
}

TEST_F(InspectTake, PosesAgreeAcrossFormatsAndWithReproduced) {
  const auto report = nlohmann::json::parse(slurp(dir() / "cam" / "report.json"));
  const Eigen::Vector3d origin(report["origin_mm"][0], report["origin_mm"][1],
                               report["origin_mm"][2]);
  const auto rows = pipeline::read_samples_csv(dir() / "cam" / "reproduced.csv");
  // Rows on the 60 Hz grid of BVH and the linear bake: t = 0, 0.5, ...,
  // 3.5 s and the last sample.
  std::vector<std::size_t> picked = {0, 15, 45, 75, 105, rows.size() - 1};
  std::vector<double> at;
  at.reserve(picked.size());
  for (std::size_t k : picked) at.push_back(rows[k].t);
  const Inspected mrs = inspect(dir() / "cam" / "c.mrs", at);
  const Inspected json = inspect(dir() / "cam" / "c.json", at);
  const Inspected gltf = inspect(dir() / "cam" / "c.gltf", at);
  const Inspected glb = inspect(dir() / "cam" / "c.glb", at);
  const Inspected bvh = inspect(dir() / "cam" / "c.bvh", at);
  const Inspected lin = inspect(dir() / "lin" / "c.glb", at);
  const Inspected wgltf = inspect(dir() / "world" / "c.gltf", at);
  const Inspected wbvh = inspect(dir() / "world" / "c.bvh", at, " --frame world");
  const Inspected wbvh_as_camera = inspect(dir() / "world" / "c.bvh", at);
  const Inspected wmrs = inspect(dir() / "world" / "c.mrs", at);
  const Inspected wjson = inspect(dir() / "world" / "c.json", at);
  EXPECT_EQ(wgltf.keys.at("frame"), "world (stated in the file)");
  EXPECT_EQ(wjson.keys.at("frame"), "world (stated in the file)");
  EXPECT_EQ(wjson.keys.at("axes"), "world frame, x horizontal, y horizontal, z up, right-handed");
  double worst_gltf = 0.0, worst_bvh = 0.0, worst_lin = 0.0;
  for (std::size_t n = 0; n < at.size(); ++n) {
    const auto& row = rows[picked[n]];
    const Pose& m = mrs.poses[n];
    EXPECT_EQ(m.t, at[n]);
    // The script against the pipeline's own reproduction.
    EXPECT_LE((m.p - (origin + row.p)).norm(), 1e-9) << "t " << at[n];
    EXPECT_LE(m.q.angularDistance(row.q), 1e-9) << "t " << at[n];
    // JSON holds the same keyframes: the same numbers.
    EXPECT_EQ(json.poses[n].p, m.p);
    EXPECT_EQ(json.poses[n].q.coeffs(), m.q.coeffs());
    // GLB holds the .gltf's data: the same numbers.
    EXPECT_EQ(glb.poses[n].p, gltf.poses[n].p);
    EXPECT_EQ(glb.poses[n].q.coeffs(), gltf.poses[n].q.coeffs());
    // float32 glTF: within 1e-4 mm and 1e-5 rad.
    const double dg = (gltf.poses[n].p - m.p).norm();
    worst_gltf = std::max(worst_gltf, dg);
    EXPECT_LE(dg, 1e-4) << "t " << at[n];
    EXPECT_LE(gltf.poses[n].q.angularDistance(m.q), 1e-5) << "t " << at[n];
    // At their sample instants BVH (1e-6 m, 1e-6 deg) and the bake.
    const double db = (bvh.poses[n].p - m.p).cwiseAbs().maxCoeff();
    worst_bvh = std::max(worst_bvh, db);
    EXPECT_LE(db, 5e-4 + 1e-9) << "t " << at[n];
    EXPECT_LE(bvh.poses[n].q.angularDistance(m.q), 3e-8) << "t " << at[n];
    const double dl = (lin.poses[n].p - m.p).norm();
    worst_lin = std::max(worst_lin, dl);
    EXPECT_LE(dl, 1e-4) << "t " << at[n];
    EXPECT_LE(lin.poses[n].q.angularDistance(m.q), 1e-5) << "t " << at[n];
    EXPECT_EQ(wjson.poses[n].p, wmrs.poses[n].p);
    // A world-frame take converted back from +Y up: its own script's poses.
    EXPECT_LE((wgltf.poses[n].p - wmrs.poses[n].p).norm(), 1e-4) << "t " << at[n];
    EXPECT_LE(wgltf.poses[n].q.angularDistance(wmrs.poses[n].q), 1e-5) << "t " << at[n];
    EXPECT_LE((wbvh.poses[n].p - wmrs.poses[n].p).cwiseAbs().maxCoeff(), 5e-4 + 1e-9);
    EXPECT_LE(wbvh.poses[n].q.angularDistance(wmrs.poses[n].q), 3e-8);
    // Read in the wrong frame, the path turns (the frame matters).
    if (n > 0) {
      EXPECT_GT((wbvh_as_camera.poses[n].p - wmrs.poses[n].p).norm(), 1.0);
    }
  }
  std::printf(
      "inspect --at at %zu times: glTF cubic %.3g mm, linear bake %.3g mm, BVH %.3g mm "
      "from the .mrs\n",
      at.size(), worst_gltf, worst_lin, worst_bvh);
}

// Exit status 2 and the message of a refused inspect.
void expect_refused(const std::string& args, const std::string& what) {
  const CommandResult r = wandrec("inspect " + args);
  EXPECT_EQ(r.status, 2) << args << "\n" << r.out;
  EXPECT_NE(r.out.find(what), std::string::npos) << args << "\n" << r.out;
}

TEST_F(InspectTake, HostileFilesExitTwoNamingThePlace) {
  const fs::path bad = dir() / "bad";
  fs::create_directories(bad);
  const std::string glb = slurp(dir() / "cam" / "c.glb");
  write_text(bad / "cut.glb", glb.substr(0, glb.size() / 2));
  expect_refused(shell_quote((bad / "cut.glb").string()),
                 (bad / "cut.glb").string() + ": byte 8: header gives a length of " +
                     std::to_string(glb.size()) + " bytes, the file has " +
                     std::to_string(glb.size() / 2));
  // A JSON motion cut inside keyframe 1 after `{"t":`: the error at the
  // line and column just past the end of the text, where a value was due.
  const std::string json = slurp(dir() / "cam" / "c.json");
  const std::size_t k1 = json.find('\n', json.find("\"keyframes\": [") + 20) + 10;
  write_text(bad / "cut.json", json.substr(0, k1));
  std::size_t line =
      1 + static_cast<std::size_t>(std::count(json.begin(), json.begin() + k1, '\n'));
  expect_refused(shell_quote((bad / "cut.json").string()),
                 (bad / "cut.json").string() + ":" + std::to_string(line) + ":10: invalid JSON");
  // A keyframe whose time goes back: the place of the value and its path.
  std::string back = json;
  const std::size_t t2 =
      back.find("{\"t\": ", back.find("{\"t\": ", back.find("\"keyframes\"")) + 1);
  back.replace(t2, 6, "{\"t\": -1, \"x\": ");
  write_text(bad / "back.json", back);
  line = 1 + static_cast<std::size_t>(std::count(back.begin(), back.begin() + t2, '\n'));
  const std::size_t col = t2 - back.rfind('\n', t2) + 6;
  expect_refused(shell_quote((bad / "back.json").string()),
                 (bad / "back.json").string() + ":" + std::to_string(line) + ":" +
                     std::to_string(col) +
                     ": keyframes[1].t: keyframe time is not after the previous one");
  write_text(bad / "c.txt", "mrscript 1\n");
  expect_refused(shell_quote((bad / "c.txt").string()), "unknown extension '.txt'");
  expect_refused(shell_quote((bad / "none.mrs").string()), "none.mrs: cannot open: no such file");
  const std::string mrs = shell_quote((dir() / "cam" / "c.mrs").string());
  expect_refused(mrs + " --at nan", "--at: expected a finite time in seconds, got 'nan'");
  expect_refused(mrs + " --at 1s", "--at: expected a finite time in seconds, got '1s'");
  expect_refused(mrs + " --frame up", "--frame: unknown frame 'up'");
  expect_refused(shell_quote((dir() / "world" / "c.gltf").string()) + " --frame camera",
                 "states the world frame");
  expect_refused(shell_quote((dir() / "world" / "c.json").string()) + " --frame camera",
                 "states the world frame");
  // A camera-frame JSON whose z points up: refused at that member.
  std::string up = json;
  const std::string z = "\"z\": \"forward\"";
  ASSERT_NE(up.find(z), std::string::npos);
  up.replace(up.find(z), z.size(), "\"z\": \"up\"");
  write_text(bad / "up.json", up);
  expect_refused(shell_quote((bad / "up.json").string()),
                 "axes.z: expected \"forward\", got \"up\"");
}

}  // namespace
}  // namespace wandrec::emit::testing
