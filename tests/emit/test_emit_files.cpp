// SPDX-License-Identifier: MIT
// parse_formats, validate_name/validate_input, emit_files (atomic, complete
// files, names) and the exactness of the JSON and CSV outputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <charconv>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cases.hpp"
#include "emit/emit.hpp"
#include "helpers.hpp"
#include "pipeline/bezier.hpp"
#include "pipeline/io/csv.hpp"

namespace wandrec::emit::testing {
namespace {

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "<no error>";
}

double parse_double(const std::string& s) {
  double v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_TRUE(ec == std::errc() && p == s.data() + s.size()) << "not a number: " << s;
  return v;
}

std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::istringstream l(line);
    for (std::string c; std::getline(l, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

TEST(EmitFormats, ParsesTheList) {
  using F = Format;
  EXPECT_EQ(parse_formats("mrs,lua,js,gltf,json,csv"),
            (std::vector<F>{F::Mrs, F::Lua, F::Js, F::Gltf, F::Json, F::Csv}));
  EXPECT_EQ(parse_formats("bvh, glb"), (std::vector<F>{F::Bvh, F::Glb}));
  EXPECT_EQ(parse_formats(" lua , mrs "), (std::vector<F>{F::Lua, F::Mrs}));
  EXPECT_EQ(parse_formats("gltf,gltf"), (std::vector<F>{F::Gltf}));
  EXPECT_NE(error_of([] { parse_formats("mrs,xml"); }).find("unknown output format 'xml'"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              parse_formats("mrs,xml");
            }).find("valid: mrs, lua, js, gltf, glb, bvh, json, csv"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_formats(""); }).find("unknown output format ''"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_formats("mrs,"); }).find("''"), std::string::npos);
  EXPECT_NE(error_of([] { parse_formats("MRS"); }).find("'MRS'"), std::string::npos);
}

TEST(EmitFormats, ParsesFrameAndGltfSampling) {
  EXPECT_EQ(parse_frame("camera"), Frame::Camera);
  EXPECT_EQ(parse_frame("world"), Frame::World);
  EXPECT_NE(error_of([] { parse_frame("Z-up"); }).find("'Z-up' (valid: camera, world)"),
            std::string::npos);
  EXPECT_TRUE(parse_gltf_sampling("cubic").cubic());
  EXPECT_EQ(parse_gltf_sampling("linear:60").rate_hz, 60.0);
  EXPECT_EQ(parse_gltf_sampling("linear:29.97").rate_hz, 29.97);
  EXPECT_EQ(to_string(parse_gltf_sampling("linear:60")), "linear:60");
  for (const char* bad : {"linear", "linear:", "linear:0", "linear:-5", "linear:60hz", "linear:nan",
                          "linear:1e9", "spline", ""}) {
    EXPECT_NE(error_of([&] { parse_gltf_sampling(bad); }).find("'" + std::string(bad) + "'"),
              std::string::npos)
        << bad;
  }
}

TEST(EmitFormats, ValidatesNames) {
  for (const char* ok : {"a", "exp1_sine", "Crescent-2", "0", "_-_"}) {
    EXPECT_NO_THROW(validate_name(ok)) << ok;
  }
  EXPECT_NO_THROW(validate_name(std::string(128, 'x')));
  EXPECT_NE(error_of([] { validate_name(std::string(129, 'x')); }).find("longer than 128"),
            std::string::npos);
  EXPECT_NE(error_of([] { validate_name(""); }).find("empty"), std::string::npos);
  for (const char* bad : {"a/b", "../x", "a.b", "a b", "x\n", "caf\xc3\xa9", "/abs", "a\\b", "."}) {
    EXPECT_NE(error_of([&] { validate_name(bad); }).find("invalid character"), std::string::npos)
        << bad;
  }
  EXPECT_NE(error_of([] { validate_name("ab/c"); }).find("position 3"), std::string::npos);
}

TEST(EmitFormats, ValidatesTheInput) {
  const EmitInput good = sine_case();
  EXPECT_NO_THROW(validate_input(good));
  auto expect = [&](auto change, const char* what) {
    EmitInput in = good;
    change(in);
    EXPECT_NE(error_of([&] { validate_input(in); }).find(what), std::string::npos)
        << "want '" << what << "', got '" << error_of([&] { validate_input(in); }) << "'";
  };
  expect([](EmitInput& in) { in.keyframes.clear(); }, "no keyframes");
  expect([](EmitInput& in) { in.name = "x/y"; }, "invalid character");
  expect([](EmitInput& in) { in.keyframes[3].s.p.y() = std::nan(""); }, "keyframe 3 position");
  expect([](EmitInput& in) { in.keyframes[2].s.v.x() = INFINITY; }, "keyframe 2 velocity");
  expect([](EmitInput& in) { in.keyframes[4].s.t = in.keyframes[3].s.t; }, "keyframe 4 time");
  expect([](EmitInput& in) { in.keyframes[1].s.q.coeffs() *= 1.01; }, "keyframe 1 orientation");
  expect([](EmitInput& in) { in.playback.time_scale = 0; }, "time scale");
  expect([](EmitInput& in) { in.curve_rate_hz = -1; }, "sampling rate");
  expect([](EmitInput& in) { in.origin.z() = std::nan(""); }, "origin");
  expect([](EmitInput& in) { in.source = "a\nb"; }, "control character at byte 1");
  expect([](EmitInput& in) { in.bvh_rate_hz = 0.5; }, "BVH frame rate");
  expect([](EmitInput& in) { in.gltf_sampling.rate_hz = -3; }, "glTF bake rate");
  expect([](EmitInput& in) { in.mesh.edge_mm = 0; }, "cube edge");
  expect([](EmitInput& in) { in.start_time_s = INFINITY; }, "start time");
  expect(
      [](EmitInput& in) {
        in.keyframes.back().s.t = 2e5;
        in.curve_rate_hz = 1e-3;
      },
      "BVH would exceed");
}

TEST(EmitFiles, WritesEveryFormatAtomically) {
  const auto in = circle_case();
  const auto dir = scratch_dir("out") / "sub";  // created by emit_files
  const auto files = emit_files(in, parse_formats("mrs,lua,js,gltf,glb,bvh,json,csv"), dir);
  const std::vector<std::string> want = {
      "exp2_circle.mrs",           "exp2_circle.lua",      "exp2_circle.js",  "exp2_circle.cjs",
      "exp2_circle.gltf",          "exp2_circle.glb",      "exp2_circle.bvh", "exp2_circle.json",
      "exp2_circle.keyframes.csv", "exp2_circle.curve.csv"};
  ASSERT_EQ(files.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(files[i], dir / want[i]);
  // Exactly these files: no temporary file is left behind.
  std::size_t count = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    ++count;
    EXPECT_NE(std::find(want.begin(), want.end(), e.path().filename().string()), want.end())
        << e.path();
  }
  EXPECT_EQ(count, want.size());
  EXPECT_EQ(slurp(dir / "exp2_circle.mrs"), render_mrs(in));
  EXPECT_EQ(slurp(dir / "exp2_circle.gltf"), render_gltf(in));
  EXPECT_EQ(slurp(dir / "exp2_circle.js"), render_js(in));
  EXPECT_EQ(slurp(dir / "exp2_circle.cjs"), render_cjs(in));
  EXPECT_EQ(slurp(dir / "exp2_circle.curve.csv"), render_csv_curve(in));

  // Writing again replaces the files whole.
  auto other = in;
  other.keyframes.pop_back();
  emit_files(other, {Format::Mrs}, dir);
  EXPECT_EQ(slurp(dir / "exp2_circle.mrs"), render_mrs(other));
}

TEST(EmitFiles, BadInputWritesNothing) {
  auto in = sine_case();
  in.keyframes[6].s.t = -5;  // not increasing
  const auto dir = scratch_dir("out");
  EXPECT_THROW(emit_files(in, {Format::Mrs, Format::Json}, dir), std::invalid_argument);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
  EXPECT_THROW(emit_files(sine_case(), {}, dir), std::invalid_argument);
  EXPECT_TRUE(std::filesystem::is_empty(dir));
}

TEST(EmitFiles, FailedWriteNamesThePathAndKeepsTheOldFile) {
  const auto in = sine_case();
  const auto dir = scratch_dir("out");
  write_text(dir / "exp1_sine.mrs", "old\n");
  std::filesystem::create_directory(dir / "exp1_sine.lua");  // cannot be replaced by a file
  try {
    emit_files(in, {Format::Lua}, dir);
    ADD_FAILURE() << "writing over a directory succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("exp1_sine.lua"), std::string::npos) << e.what();
  }
  EXPECT_EQ(slurp(dir / "exp1_sine.mrs"), "old\n");
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
}

TEST(EmitTables, JsonHoldsKeyframesAndCurveExactly) {
  for (const auto& in : all_cases()) {
    const auto j = nlohmann::json::parse(render_json(in));
    EXPECT_EQ(j["format"], "wandrec-motion");
    EXPECT_EQ(j["name"], in.name);
    EXPECT_EQ(j["relative"], in.relative);
    EXPECT_EQ(j["origin"][0].get<double>(), in.origin.x());
    EXPECT_EQ(j["call"]["scale"].get<double>(), in.playback.time_scale);
    ASSERT_EQ(j["keyframes"].size(), in.keyframes.size());
    for (std::size_t i = 0; i < in.keyframes.size(); ++i) {
      const auto& jk = j["keyframes"][i];
      const auto& s = in.keyframes[i].s;
      EXPECT_EQ(jk["t"].get<double>(), s.t);
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(jk["p"][c].get<double>(), s.p[c]);
        EXPECT_EQ(jk["v"][c].get<double>(), s.v[c]);
      }
      EXPECT_EQ(jk.contains("v_in"), in.keyframes[i].v_in.has_value());
      if (in.keyframes[i].v_in) {
        for (int c = 0; c < 3; ++c)
          EXPECT_EQ(jk["v_in"][c].get<double>(), (*in.keyframes[i].v_in)[c]);
      }
      EXPECT_EQ(jk["q"][0].get<double>(), s.q.w());
      EXPECT_EQ(jk["q"][3].get<double>(), s.q.z());
      EXPECT_EQ(jk["index"].get<std::size_t>(), in.keyframes[i].index);
      EXPECT_EQ(jk["reason"], pipeline::to_string(in.keyframes[i].reason));
    }
    // 100 Hz over the span, last sample exactly on the last keyframe.
    const double t0 = in.keyframes.front().s.t, t1 = in.keyframes.back().s.t;
    const auto& samples = j["curve"]["samples"];
    EXPECT_NEAR(static_cast<double>(samples.size()), (t1 - t0) * 100.0 + 1.0, 1.0);
    EXPECT_EQ(samples.back()["t"].get<double>(), t1);
    for (const auto& smp : samples) {
      const double t = smp["t"].get<double>();
      const auto c = pipeline::evaluate(in.keyframes, t);
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(smp["p"][k].get<double>(), c.p[k]) << in.name << " t=" << t;
        ASSERT_EQ(smp["v"][k].get<double>(), c.v[k]);
      }
      ASSERT_EQ(smp["q"][1].get<double>(), c.q.x());
    }
  }
}

// The column of `name` in a header row.
std::size_t col(const std::vector<std::string>& header, const std::string& name) {
  const auto it = std::find(header.begin(), header.end(), name);
  EXPECT_NE(it, header.end()) << "no column " << name;
  return static_cast<std::size_t>(it - header.begin());
}

TEST(EmitTables, CsvHoldsKeyframesAndCurveExactly) {
  // One keyframe layout: the pipeline's keyframes.csv, both velocities.
  const std::vector<std::string> kf_header = {
      "index", "reason", "t",  "x",     "y",     "z",     "qw",     "qx",     "qy",    "qz",
      "rx",    "ry",     "rz", "vx_in", "vy_in", "vz_in", "vx_out", "vy_out", "vz_out"};
  for (const auto& split : {bounce_case(), random_split_case(14), crescent_case()}) {
    const auto kf = csv_rows(render_csv_keyframes(split));
    ASSERT_EQ(kf.size(), split.keyframes.size() + 1);
    EXPECT_EQ(kf[0], kf_header);
    EXPECT_EQ(render_csv_keyframes(split), pipeline::format_keyframes_csv(split.keyframes));
    std::size_t splits = 0;
    for (std::size_t i = 0; i < split.keyframes.size(); ++i) {
      const auto& r = kf[i + 1];
      const auto& k = split.keyframes[i];
      ASSERT_EQ(r.size(), kf_header.size());
      EXPECT_EQ(r[col(kf[0], "index")], std::to_string(k.index));
      EXPECT_EQ(r[col(kf[0], "reason")], pipeline::to_string(k.reason));
      EXPECT_EQ(parse_double(r[col(kf[0], "t")]), k.s.t);
      EXPECT_EQ(parse_double(r[col(kf[0], "y")]), k.s.p.y());
      EXPECT_NEAR(parse_double(r[col(kf[0], "qz")]), k.s.q.z(), 1e-15);  // written normalised
      const Eigen::Vector3d& vin = pipeline::incoming_velocity(k);
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(parse_double(r[col(kf[0], "vx_in") + c]), vin[c]);
        EXPECT_EQ(parse_double(r[col(kf[0], "vx_out") + c]), k.s.v[c]);
      }
      splits += k.v_in && (*k.v_in - k.s.v).norm() > 1.0;
    }
    if (split.name != "exp3-crescent") {
      EXPECT_GT(splits, 0u) << split.name;
    }
  }
  // The curve: a sample file (t,x,y,z,qw..qz,rx..rz,vx..vz) that reads back.
  const auto in = crescent_case();
  const auto cv = csv_rows(render_csv_curve(in));
  const auto times = curve_times(in);
  ASSERT_EQ(cv.size(), times.size() + 1);
  EXPECT_EQ(times.size(), 601u);  // 6 s at 100 Hz, both ends
  EXPECT_EQ(cv[0], (std::vector<std::string>{"t", "x", "y", "z", "qw", "qx", "qy", "qz", "rx", "ry",
                                             "rz", "vx", "vy", "vz"}));
  for (std::size_t i = 0; i < times.size(); ++i) {
    const auto& r = cv[i + 1];
    ASSERT_EQ(r.size(), 14u);
    const auto c = pipeline::evaluate(in.keyframes, times[i]);
    EXPECT_EQ(parse_double(r[0]), times[i]);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(parse_double(r[1 + k]), c.p[k]);
      ASSERT_EQ(parse_double(r[11 + k]), c.v[k]);
    }
    ASSERT_NEAR(parse_double(r[5]), c.q.x(), 1e-15);
  }
  const auto back = pipeline::parse_samples_csv(render_csv_curve(in), "curve.csv");
  ASSERT_EQ(back.size(), times.size());
  EXPECT_EQ(back[17].t, times[17]);
  EXPECT_EQ(back[17].p, pipeline::evaluate(in.keyframes, times[17]).p);
}

TEST(EmitTables, MethodTimeFollowsTheCallSettings) {
  Playback once{2.0, 0.5, false};
  EXPECT_DOUBLE_EQ(method_time(once, 1.0, 5.0, 2.0), 1.0);
  EXPECT_DOUBLE_EQ(method_time(once, 1.0, 5.0, 6.0), 3.0);
  EXPECT_DOUBLE_EQ(method_time(once, 1.0, 5.0, 0.0), 0.0);  // before: evaluate holds
  Playback loop{2.0, 2.0, true};
  EXPECT_DOUBLE_EQ(method_time(loop, 1.0, 5.0, 3.0), 3.0);         // d = 2
  EXPECT_DOUBLE_EQ(method_time(loop, 1.0, 5.0, 5.0), 3.0);         // d = 6 -> 2
  EXPECT_DOUBLE_EQ(method_time(loop, 1.0, 5.0, 1.5), 4.0);         // d = -1 -> 3
  EXPECT_DOUBLE_EQ(method_time(loop, 1.0, 5.0, 2.0 + 20.0), 1.0);  // whole loops
}

}  // namespace
}  // namespace wandrec::emit::testing
