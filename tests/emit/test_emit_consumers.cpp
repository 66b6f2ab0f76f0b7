// SPDX-License-Identifier: MIT
// The glTF, GLB and BVH of `wandrec process` opened by the programs users
// open them with, compared with the run's reproduced.csv (the curve at
// every input time) turned to the consumer's frame:
//  - three.js in node (GLTFLoader + AnimationMixer): cubic .gltf and .glb
//    within 1e-3 mm and 1e-3 deg; baked .glb within the bake error that
//    report.json states;
//  - Blender (Debian's blender, headless, bundled importers) at 100
//    instants: baked .glb within 0.05 mm and 0.05 deg; the cubic .glb's
//    difference (Blender drops the tangents) is measured and printed; BVH
//    within 0.05 mm and 0.05 deg.
// Blender is looked for at configure time; without it the Blender test is
// skipped, and fails under CI=true.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "common/number_format.hpp"
#include "emit/emit.hpp"
#include "helpers.hpp"
#include "pipeline/io/csv.hpp"
#include "tests/support/skip.hpp"

namespace wandrec::emit::testing {
namespace {

using nlohmann::json;
constexpr double kDeg = 180.0 / std::numbers::pi;

// A hand-drawn loop: 8 s at 100 Hz starting at t = 12.5 s on the
// recording's clock, about 150 mm/s, turning about a tilted axis.
std::string take_csv() {
  std::string s = "t,x,y,z,qw,qx,qy,qz\n";
  for (int i = 0; i < 800; ++i) {
    const double t = i / 100.0, a = 0.8 * t;
    const Eigen::Vector3d p(120 * std::cos(a) + 30, 80 * std::sin(a), 400 + 25 * std::sin(1.7 * t));
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.5 * t, Eigen::Vector3d(1, 2, 2).normalized()));
    s += format_double(12.5 + t) + "," + format_double(p.x()) + "," + format_double(p.y()) + "," +
         format_double(p.z()) + "," + format_double(q.w()) + "," + format_double(q.x()) + "," +
         format_double(q.y()) + "," + format_double(q.z()) + "\n";
  }
  return s;
}

// A ball bouncing elastically off the floor (z = 0, world frame) from
// 400 mm, 4 s at 100 Hz starting at t = 12.5 s, drifting 150 mm/s and
// turning: 7 bounces, each between two samples, where the velocity jumps
// by 5.6 m/s (break keyframes with split tangents).
std::string bounce_csv() {
  const double g = 9810, H = 400, T = 2 * std::sqrt(2 * H / g);
  std::string s = "t,x,y,z,qw,qx,qy,qz\n";
  for (int i = 0; i < 400; ++i) {
    const double t = i / 100.0, phi = std::fmod(t + T / 2, T) - T / 2;
    const Eigen::Vector3d p(150 * t - 300, 40, H - 0.5 * g * phi * phi);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.7 * t, Eigen::Vector3d(2, 1, 2).normalized()));
    s += format_double(12.5 + t) + "," + format_double(p.x()) + "," + format_double(p.y()) + "," +
         format_double(p.z()) + "," + format_double(q.w()) + "," + format_double(q.x()) + "," +
         format_double(q.y()) + "," + format_double(q.z()) + "\n";
  }
  return s;
}

// One `wandrec process` run and its reproduced curve in glTF's +Y up frame
// (metres, world positions: origin + p).
struct TakeRun {
  std::filesystem::path out;
  std::vector<double> times;  // glTF / BVH seconds (0 = first keyframe)
  std::vector<Eigen::Vector3d> p;
  std::vector<Eigen::Quaterniond> q;
  json report;
};

TakeRun process(const std::string& label, const std::string& flags, Frame frame,
                const std::string& csv = take_csv()) {
  const auto dir = scratch_dir(label);
  write_text(dir / "take.csv", csv);
  TakeRun r;
  r.out = dir / "out";
  const auto res = run_command(
      wandrec::test::program_command("tools/wandrec") + " process --in " +
      shell_quote((dir / "take.csv").string()) + " --out " + shell_quote(r.out.string()) +
      (flags.find("--rd ") == std::string::npos ? " --rd 500" : "") + " --name wand " + flags);
  EXPECT_EQ(res.status, 0) << res.out;
  r.report = json::parse(slurp(r.out / "report.json"));
  const auto rep = pipeline::read_samples_csv(r.out / "reproduced.csv");
  const auto keys = pipeline::read_samples_csv(r.out / "keyframes.csv");
  const Eigen::Matrix3d C = yup_from_input(frame);
  const auto o = r.report["origin_mm"].get<std::vector<double>>();
  const Eigen::Vector3d origin(o[0], o[1], o[2]);
  EXPECT_TRUE(r.report["relative"].get<bool>());
  for (const auto& s : rep) {
    r.times.push_back(s.t - keys.front().t);
    r.p.push_back(C * (origin + s.p) * 1e-3);
    r.q.push_back(Eigen::Quaterniond(C) * s.q);
  }
  return r;
}

Eigen::Quaterniond quat(const std::vector<double>& s) {
  return Eigen::Quaterniond(s[3], s[4], s[5], s[6]).normalized();
}

double degrees_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b) * kDeg;
}

struct Diff {
  double mm = 0, deg = 0;
};

json three(const std::filesystem::path& file, const std::vector<double>& times) {
  std::string cmd = shell_quote(WANDREC_NODE) + " " +
                    shell_quote(std::string(WANDREC_SOURCE_DIR) + "/tests/emit/three_sample.mjs") +
                    " " + shell_quote(WANDREC_THREE_PREFIX) + " " + shell_quote(file.string()) +
                    " wand";
  for (double t : times) cmd += " " + format_double(t);
  const auto r = run_command(cmd);
  EXPECT_EQ(r.status, 0) << r.out;
  return r.status == 0 ? json::parse(r.out) : json::object();
}

// Largest difference of three.js's samples from the run's curve.
Diff three_diff(const json& j, const TakeRun& run) {
  Diff d;
  for (std::size_t i = 0; i < run.times.size() && i < j["samples"].size(); ++i) {
    const auto s = j["samples"][i].get<std::vector<double>>();
    d.mm = std::max(d.mm, (Eigen::Vector3d(s[0], s[1], s[2]) - run.p[i]).norm() * 1e3);
    d.deg = std::max(d.deg, degrees_between(quat(s), run.q[i]));
  }
  return d;
}

// Runs tests/emit/blender_sample.py on `jobs` in headless Blender; its results.
json run_blender(const std::string& blender, const std::filesystem::path& dir, const json& jobs) {
  write_text(dir / "jobs.json", jobs.dump());
  const auto r = run_command(
      shell_quote(blender) + " -b --factory-startup --python " +
      shell_quote(std::string(WANDREC_SOURCE_DIR) + "/tests/emit/blender_sample.py") + " -- " +
      shell_quote((dir / "jobs.json").string()) + " " + shell_quote((dir / "out.json").string()));
  EXPECT_EQ(r.status, 0) << r.out;
  if (r.status != 0) return json::array();
  const json res = json::parse(slurp(dir / "out.json"));
  EXPECT_EQ(res.size(), jobs.size()) << r.out;
  return res;
}

TEST(EmitConsumers, ThreeJsPlaysTheReproducedCurve) {
  const TakeRun cubic = process("cubic", "--emit gltf,glb", Frame::Camera);
  for (const char* file : {"wand.gltf", "wand.glb"}) {
    const json j = three(cubic.out / file, cubic.times);
    ASSERT_EQ(j["samples"].size(), cubic.times.size()) << file;
    EXPECT_EQ(j["scene"], "wand-scene");
    EXPECT_EQ(j["parent"], "wand-origin");
    EXPECT_FALSE(j["is_scene"].get<bool>());
    const Diff d = three_diff(j, cubic);
    EXPECT_LT(d.mm, 1e-3) << file;
    EXPECT_LT(d.deg, 1e-3) << file;
    std::printf("three.js %s vs reproduced.csv: max %.3g mm, %.3g deg over %zu times\n", file, d.mm,
                d.deg, cubic.times.size());
  }
  // A take with velocity breaks: the CUBICSPLINE in- and out-tangents
  // differ at every bounce.
  const TakeRun bounce =
      process("bounce", "--emit glb --frame world --rd 10000", Frame::World, bounce_csv());
  EXPECT_EQ(bounce.report["keyframe_reasons"]["break"].get<int>(), 7);
  {
    const json jb = three(bounce.out / "wand.glb", bounce.times);
    ASSERT_EQ(jb["samples"].size(), bounce.times.size());
    const Diff d = three_diff(jb, bounce);
    EXPECT_LT(d.mm, 1e-3);
    EXPECT_LT(d.deg, 1e-3);
    std::printf("three.js bounce .glb vs reproduced.csv: max %.3g mm, %.3g deg over %zu times\n",
                d.mm, d.deg, bounce.times.size());
  }
  const TakeRun baked =
      process("baked", "--emit glb --frame world --gltf-sampling linear:60", Frame::World);
  const json j = three(baked.out / "wand.glb", baked.times);
  ASSERT_EQ(j["samples"].size(), baked.times.size());
  const Diff d = three_diff(j, baked);
  const json& bake = baked.report["gltf_bake"];
  EXPECT_EQ(bake["rate_hz"].get<double>(), 60.0);
  EXPECT_LT(d.mm, bake["position_max_mm"].get<double>() + 1e-4);
  EXPECT_GT(d.mm, 0.3 * bake["position_max_mm"].get<double>());
  EXPECT_LT(d.deg, bake["rotation_max_deg"].get<double>() + 1e-3);
  std::printf("three.js baked .glb vs reproduced.csv: max %.3g mm (report: %.3g mm), %.3g deg\n",
              d.mm, bake["position_max_mm"].get<double>(), d.deg);
}

// Blender Z up from glTF/BVH Y up: (x, y, z) -> (x, -z, y).
Eigen::Matrix3d blender_from_yup() {
  Eigen::Matrix3d b;
  b << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  return b;
}

TEST(EmitConsumers, BlenderImportsGlbAndBvh) {
  const std::string blender = WANDREC_BLENDER;
  if (blender.empty()) WANDREC_SKIP_UNLESS_CI("blender not found (scripts/bootstrap installs it)");
  const auto dir = scratch_dir("blender");
  write_text(dir / "cube.toml",
             "family = \"tag36h11\"\ntag_size_mm = 40.0\nedge_mm = 60.0\n"
             "[[faces]]\nid = 10\nnormal = \"+x\"\n[[faces]]\nid = 11\nnormal = \"-x\"\n");
  const TakeRun baked =
      process("baked",
              "--emit glb,bvh --frame world --gltf-sampling linear:60 --bvh-rate 100 "
              "--cube " +
                  shell_quote((dir / "cube.toml").string()),
              Frame::World);
  const TakeRun cubic = process("cubic", "--emit glb", Frame::Camera);
  // 100 instants spread over the take (rows of reproduced.csv); the BVH
  // at 100 Hz has a frame at every input time.
  std::vector<std::size_t> rows;
  for (std::size_t i = 0; i < 100; ++i) rows.push_back(i * (baked.times.size() - 1) / 99);
  std::vector<double> times;
  std::vector<int> frames;
  for (std::size_t i : rows) {
    times.push_back(baked.times[i]);
    frames.push_back(static_cast<int>(std::lround(baked.times[i] * 100.0)) + 1);
    EXPECT_NEAR((frames.back() - 1) / 100.0, baked.times[i], 1e-9);
  }
  const json jobs = json::array(
      {{{"kind", "gltf"},
        {"file", (baked.out / "wand.glb").string()},
        {"object", "wand"},
        {"times", times},
        {"shading", "FLAT"}},
       {{"kind", "gltf"},
        {"file", (cubic.out / "wand.glb").string()},
        {"object", "wand"},
        {"times", times},
        {"shading", "FLAT"}},
       {{"kind", "bvh"}, {"file", (baked.out / "wand.bvh").string()}, {"frames", frames}}});
  const json res = run_blender(blender, dir, jobs);
  ASSERT_EQ(res.size(), 3u);
  const Eigen::Matrix3d B = blender_from_yup();
  const Eigen::Quaterniond Bq(B);
  auto compare_gltf = [&](const json& got, const TakeRun& run) {
    Diff d;
    EXPECT_EQ(got["samples"].size(), rows.size());
    for (std::size_t k = 0; k < rows.size() && k < got["samples"].size(); ++k) {
      const auto s = got["samples"][k].get<std::vector<double>>();
      const std::size_t i = rows[k];
      d.mm = std::max(d.mm, (Eigen::Vector3d(s[0], s[1], s[2]) - B * run.p[i]).norm() * 1e3);
      // Blender turns the node's frame with the scene: B R B^T.
      d.deg = std::max(d.deg, degrees_between(quat(s), Bq * run.q[i] * Bq.conjugate()));
    }
    return d;
  };
  const Diff lin = compare_gltf(res[0], baked);
  EXPECT_LT(lin.mm, 0.05);
  EXPECT_LT(lin.deg, 0.05);
  EXPECT_EQ(res[0]["props"]["input_frame"], "world");
  EXPECT_EQ(res[0]["props"]["axes"].get<std::string>().rfind("+Y up", 0), 0u);
  const Diff cub = compare_gltf(res[1], cubic);
  std::printf(
      "blender .glb linear:60 vs reproduced.csv: max %.3g mm, %.3g deg; cubic: max %.3g mm, "
      "%.3g deg (100 instants)\n",
      lin.mm, lin.deg, cub.mm, cub.deg);
  // BVH: the bone's world position; its rotation relative to the first
  // frame (the importer's rest bone adds a fixed turn).
  const json& bvh = res[2];
  ASSERT_EQ(bvh["samples"].size(), rows.size());
  EXPECT_EQ(bvh["props"]["fps"].get<double>(), 100.0);
  Diff d;
  const auto s0 = bvh["samples"][0].get<std::vector<double>>();
  const Eigen::Quaterniond rest = quat(s0).conjugate() * (Bq * baked.q[rows[0]]);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto s = bvh["samples"][k].get<std::vector<double>>();
    const std::size_t i = rows[k];
    d.mm = std::max(d.mm, (Eigen::Vector3d(s[0], s[1], s[2]) - B * baked.p[i]).norm() * 1e3);
    d.deg = std::max(d.deg, degrees_between(quat(s) * rest, Bq * baked.q[i]));
  }
  EXPECT_LT(d.mm, 0.05);
  EXPECT_LT(d.deg, 0.05);
  std::printf("blender .bvh vs reproduced.csv: max %.3g mm, %.3g deg (100 frames)\n", d.mm, d.deg);
}

// The bounce take in Blender: glTF baked at the input rate and BVH at the
// input rate have a sample on every input time, so at those times both
// hold the curve with its breaks; between samples the bounce's corner is
// cut (docs/emitters.md).
TEST(EmitConsumers, BlenderImportsABounce) {
  const std::string blender = WANDREC_BLENDER;
  if (blender.empty()) WANDREC_SKIP_UNLESS_CI("blender not found (scripts/bootstrap installs it)");
  const auto dir = scratch_dir("blender-bounce");
  const TakeRun run = process("bounce-baked",
                              "--emit glb,bvh --frame world --rd 10000 --gltf-sampling linear:100 "
                              "--bvh-rate 100",
                              Frame::World, bounce_csv());
  EXPECT_EQ(run.report["keyframe_reasons"]["break"].get<int>(), 7);
  std::vector<std::size_t> rows;
  std::vector<double> times;
  std::vector<int> frames;
  for (std::size_t i = 0; i < 100; ++i) {
    rows.push_back(i * (run.times.size() - 1) / 99);
    times.push_back(run.times[rows.back()]);
    frames.push_back(static_cast<int>(std::lround(times.back() * 100.0)) + 1);
  }
  const json jobs = json::array(
      {{{"kind", "gltf"},
        {"file", (run.out / "wand.glb").string()},
        {"object", "wand"},
        {"times", times},
        {"shading", "FLAT"}},
       {{"kind", "bvh"}, {"file", (run.out / "wand.bvh").string()}, {"frames", frames}}});
  const json res = run_blender(blender, dir, jobs);
  ASSERT_EQ(res.size(), 2u);
  const Eigen::Matrix3d B = blender_from_yup();
  const Eigen::Quaterniond Bq(B);
  Diff glb, bvh;
  ASSERT_EQ(res[0]["samples"].size(), rows.size());
  ASSERT_EQ(res[1]["samples"].size(), rows.size());
  const Eigen::Quaterniond rest =
      quat(res[1]["samples"][0].get<std::vector<double>>()).conjugate() * (Bq * run.q[rows[0]]);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const std::size_t i = rows[k];
    const auto g = res[0]["samples"][k].get<std::vector<double>>();
    glb.mm = std::max(glb.mm, (Eigen::Vector3d(g[0], g[1], g[2]) - B * run.p[i]).norm() * 1e3);
    glb.deg = std::max(glb.deg, degrees_between(quat(g), Bq * run.q[i] * Bq.conjugate()));
    const auto b = res[1]["samples"][k].get<std::vector<double>>();
    bvh.mm = std::max(bvh.mm, (Eigen::Vector3d(b[0], b[1], b[2]) - B * run.p[i]).norm() * 1e3);
    bvh.deg = std::max(bvh.deg, degrees_between(quat(b) * rest, Bq * run.q[i]));
  }
  EXPECT_LT(glb.mm, 0.05);
  EXPECT_LT(glb.deg, 0.05);
  EXPECT_LT(bvh.mm, 0.05);
  EXPECT_LT(bvh.deg, 0.05);
  std::printf("blender bounce .glb linear:100 max %.3g mm, %.3g deg; .bvh max %.3g mm, %.3g deg\n",
              glb.mm, glb.deg, bvh.mm, bvh.deg);
}

}  // namespace
}  // namespace wandrec::emit::testing
