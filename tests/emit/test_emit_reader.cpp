// SPDX-License-Identifier: MIT
// The readers of the emitted files (emit/reader.hpp) against the curve
// they were rendered from (pipeline::evaluate of the keyframes, the ground
// truth): every format of every test case read back and evaluated, the
// exact bounding box against dense sampling, and hostile input (truncated
// and corrupted GLB, bad JSON, broken accessors, NaN, short BVH) refused at
// the right place.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "cases.hpp"
#include "common/number_format.hpp"
#include "emit/reader.hpp"
#include "helpers.hpp"
#include "pipeline/bezier.hpp"

namespace wandrec::emit::testing {
namespace {

using nlohmann::json;

Eigen::Vector3d world(const EmitInput& in, double t) {
  return (in.relative ? in.origin : Eigen::Vector3d::Zero()) +
         pipeline::evaluate(in.keyframes, t).p;
}

double angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.normalized().angularDistance(b.normalized());
}

// The float32 bound of a glTF file of `in`: positions (m) and times (s)
// rounded to 24 bits, the times scaled by the fastest velocity (a time
// shift moves the pose by v dt).
double float32_bound_mm(const EmitInput& in) {
  double p = 0.0, v = 0.0, t = 0.0;
  for (const auto& k : in.keyframes) {
    p = std::max(p, k.s.p.norm());
    v = std::max(v, k.s.v.norm());
    if (k.v_in) v = std::max(v, k.v_in->norm());
    t = std::max(t, std::abs(k.s.t - in.keyframes.front().s.t));
  }
  if (!in.relative) p += in.origin.norm();
  return 8.0 * std::ldexp(1.0, -24) * (p + v * t) + 1e-9;
}

Motion read(const EmitInput& in, MotionFormat f) {
  std::string bytes;
  switch (f) {
    case MotionFormat::Mrs: bytes = render_mrs(in); break;
    case MotionFormat::Json: bytes = render_json(in); break;
    case MotionFormat::Gltf: bytes = render_gltf(in); break;
    case MotionFormat::Glb: bytes = render_glb(in); break;
    case MotionFormat::Bvh: bytes = render_bvh(in); break;
  }
  return read_motion(bytes, f, in.name + "." + to_string(f));
}

// Every third probe time (the tests run unoptimised in the dev build).
std::vector<double> some_times(const EmitInput& in) {
  std::vector<double> out;
  const auto all = probe_times(in);
  for (std::size_t i = 0; i < all.size(); i += 3) out.push_back(all[i]);
  for (const auto& k : in.keyframes) out.push_back(k.s.t);
  return out;
}

TEST(EmitReader, KeyframeFormatsPlayTheCurveExactly) {
  for (EmitInput in : all_cases()) {
    in.curve_rate_hz = 20;  // the JSON's curve, checked against the keyframes on reading
    for (MotionFormat f : {MotionFormat::Mrs, MotionFormat::Json}) {
      const Motion m = read(in, f);
      EXPECT_EQ(m.name, in.name);
      EXPECT_EQ(m.count, in.keyframes.size());
      EXPECT_FALSE(m.sampled);
      EXPECT_EQ(m.t_first, in.keyframes.front().s.t);
      EXPECT_EQ(m.t_last, in.keyframes.back().s.t);
      for (double t : some_times(in)) {
        const MotionPose p = pose_at(m, t, Frame::Camera);
        EXPECT_EQ(p.position_mm, world(in, t)) << in.name << " " << to_string(f) << " t " << t;
        EXPECT_LE(angle(p.orientation, pipeline::evaluate(in.keyframes, t).q), 1e-12);
        EXPECT_GE(p.orientation.w(), 0.0);
      }
    }
  }
}

TEST(EmitReader, CubicGltfAndGlbPlayTheCurveWithinFloat32) {
  double worst_ratio = 0.0;
  for (EmitInput in : all_cases()) {
    in.gltf_mesh = false;
    for (Frame frame : {Frame::Camera, Frame::World}) {
      in.frame = frame;
      const double bound = float32_bound_mm(in);
      for (MotionFormat f : {MotionFormat::Gltf, MotionFormat::Glb}) {
        const Motion m = read(in, f);
        ASSERT_TRUE(m.frame.has_value());
        EXPECT_EQ(*m.frame, frame);
        EXPECT_EQ(m.name, in.name);
        EXPECT_EQ(m.count, in.keyframes.size());
        EXPECT_EQ(m.sampled, in.keyframes.size() < 2);
        EXPECT_NEAR(m.t_last - m.t_first, in.keyframes.back().s.t - in.keyframes.front().s.t, 1e-6);
        for (double t : some_times(in)) {
          // The other frame would turn the path: the stated one is used.
          const MotionPose p = pose_at(m, t, recording_frame(m, Frame::Camera));
          const double d = (p.position_mm - world(in, t)).norm();
          EXPECT_LE(d, bound) << in.name << " " << to_string(f) << " t " << t;
          worst_ratio = std::max(worst_ratio, d / bound);
          // float32 quaternions slerped: within 1e-5 rad (6e-4 deg).
          EXPECT_LE(angle(p.orientation, pipeline::evaluate(in.keyframes, t).q), 1e-5)
              << in.name << " t " << t;
        }
      }
    }
  }
  std::printf("cubic glTF: worst position error %.3g of the float32 bound\n", worst_ratio);
}

TEST(EmitReader, BakedGltfAndBvhHoldTheCurveAtTheirSamples) {
  for (EmitInput in : all_cases()) {
    if (in.keyframes.size() < 2) continue;
    in.gltf_sampling = parse_gltf_sampling("linear:50");
    in.bvh_rate_hz = 40;
    const double t0 = in.keyframes.front().s.t, t1 = in.keyframes.back().s.t;
    const Motion g = read(in, MotionFormat::Glb);
    EXPECT_TRUE(g.sampled);
    EXPECT_EQ(g.count, gltf_bake_error(in).samples);
    EXPECT_EQ(g.interpolation, "translation LINEAR, rotation LINEAR");
    const double bound = float32_bound_mm(in);
    for (std::size_t i = 0; i < g.count; ++i) {
      const double tf = g.translation->times[i];  // float32 sample times
      const MotionPose p = pose_at(g, g.time_offset + tf, *g.frame);
      const double t = t0 + tf;
      EXPECT_LE((p.position_mm - world(in, t)).norm(), bound) << in.name << " sample " << i;
      EXPECT_LE(angle(p.orientation, pipeline::evaluate(in.keyframes, t).q), 1e-6);
    }
    const Motion b = read(in, MotionFormat::Bvh);
    const auto frames = static_cast<std::size_t>(std::floor((t1 - t0) * 40 + 1e-9)) + 1;
    EXPECT_EQ(b.count, frames);
    EXPECT_TRUE(b.sampled);
    EXPECT_FALSE(b.frame.has_value());
    EXPECT_DOUBLE_EQ(b.t_last, static_cast<double>(frames - 1) / 40);
    for (std::size_t i = 0; i < frames; ++i) {
      // BVH's six decimals of metres and degrees: half a micrometre, and
      // three half-micro-degree angles.
      const MotionPose p = pose_at(b, static_cast<double>(i) / 40, Frame::Camera);
      const double t = std::min(t1, t0 + static_cast<double>(i) / 40);
      EXPECT_LE((p.position_mm - world(in, t)).cwiseAbs().maxCoeff(), 5e-4 + 1e-9)
          << in.name << " frame " << i;
      EXPECT_LE(angle(p.orientation, pipeline::evaluate(in.keyframes, t).q),
                3 * 5e-7 * M_PI / 180 + 1e-12)
          << in.name << " frame " << i;
    }
  }
}

TEST(EmitReader, BoundsAreTheCurvesExtremes) {
  for (EmitInput in : all_cases()) {
    const double t0 = in.keyframes.front().s.t, t1 = in.keyframes.back().s.t;
    Eigen::AlignedBox3d dense;
    constexpr int kSteps = 3000;
    double vmax = 0.0;
    for (int i = 0; i <= kSteps; ++i) {
      const double t = t0 + (t1 - t0) * i / kSteps;
      dense.extend(world(in, t));
      vmax = std::max(vmax, pipeline::evaluate(in.keyframes, t).v.norm());
    }
    for (const auto& k : in.keyframes) dense.extend(world(in, k.s.t));
    // Between dense samples the curve passes an extreme by at most v dt.
    const double slack = vmax * (t1 - t0) / kSteps + 1e-9;
    const Eigen::AlignedBox3d box = position_bounds(read(in, MotionFormat::Mrs), Frame::Camera);
    for (int c = 0; c < 3; ++c) {
      EXPECT_LE(box.min()[c], dense.min()[c] + 1e-9) << in.name;
      EXPECT_GE(box.min()[c], dense.min()[c] - slack) << in.name;
      EXPECT_GE(box.max()[c], dense.max()[c] - 1e-9) << in.name;
      EXPECT_LE(box.max()[c], dense.max()[c] + slack) << in.name;
    }
    in.frame = Frame::World;
    const Eigen::AlignedBox3d gb = position_bounds(read(in, MotionFormat::Gltf), Frame::World);
    EXPECT_LE((gb.min() - box.min()).norm() + (gb.max() - box.max()).norm(),
              4 * float32_bound_mm(in))
        << in.name;
  }
}

// The InputError of reading `bytes`, or a failure when there is none.
InputError error_of(const std::string& bytes, MotionFormat f, const std::string& file) {
  try {
    read_motion(bytes, f, file);
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << file << " was accepted";
  return InputError(file, "accepted");
}

std::uint32_t u32(const std::string& b, std::size_t off) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + off, 4);
  return v;
}

TEST(EmitReader, TruncatedOrCorruptGlbIsRefusedAtItsByte) {
  const EmitInput in = circle_case();
  const std::string glb = render_glb(in);
  // Every truncation: the header's length no longer matches.
  for (std::size_t n = 0; n < glb.size(); n += (n < 64 ? 1 : 97)) {
    const InputError e = error_of(glb.substr(0, n), MotionFormat::Glb, "t.glb");
    EXPECT_EQ(e.message().rfind(n < 12 ? "byte " + std::to_string(n) : "byte 8:", 0), 0u)
        << n << ": " << e.what();
  }
  // A JSON chunk length past the end (with the header's length fixed).
  std::string bad = glb;
  const std::uint32_t huge = 0x7ffffff0;
  std::memcpy(bad.data() + 12, &huge, 4);
  EXPECT_EQ(error_of(bad, MotionFormat::Glb, "t.glb").message().rfind("byte 12: JSON chunk", 0),
            0u);
  // A BIN chunk longer than the file.
  const std::size_t bin_at = 20 + u32(glb, 12);
  bad = glb;
  std::memcpy(bad.data() + bin_at, &huge, 4);
  EXPECT_EQ(error_of(bad, MotionFormat::Glb, "t.glb")
                .message()
                .rfind("byte " + std::to_string(bin_at) + ": BIN chunk", 0),
            0u);
  // A NaN time: the accessor and the element are named.
  bad = glb;
  const float nan = std::nanf("");
  std::memcpy(bad.data() + bin_at + 8 + 4, &nan, 4);  // time 1 of accessor 0
  const InputError e = error_of(bad, MotionFormat::Glb, "t.glb");
  EXPECT_NE(e.message().find("accessors[0]: element 1 is not finite"), std::string::npos)
      << e.what();
  EXPECT_EQ(e.message().rfind("byte ", 0), 0u) << e.what();
  EXPECT_EQ(error_of("glTF", MotionFormat::Glb, "t.glb").message(),
            "byte 4: shorter than the 12-byte GLB header");
}

// The 1-based line and column of the first occurrence of `needle`.
// With `unique`, the needle must occur once.
std::pair<std::size_t, std::size_t> place_of(const std::string& text, const std::string& needle,
                                             bool unique = true) {
  const std::size_t at = text.find(needle);
  EXPECT_NE(at, std::string::npos) << needle;
  if (unique) {
    EXPECT_EQ(text.find(needle, at + 1), std::string::npos) << "ambiguous: " << needle;
  }
  std::size_t line = 1, start = 0;
  for (std::size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++line;
      start = i + 1;
    }
  }
  return {line, at - start + 1};
}

TEST(EmitReader, BrokenGltfIsRefusedAtTheValue) {
  const EmitInput in = circle_case();
  json doc = json::parse(render_gltf(in));
  auto refuse = [&](const json& d, const std::string& needle, const std::string& what,
                    bool unique = true) {
    const std::string text = d.dump(2);
    const InputError e = error_of(text, MotionFormat::Gltf, "t.gltf");
    const auto [line, col] = place_of(text, needle, unique);
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), col) << e.what();
    EXPECT_NE(e.message().find(what), std::string::npos) << e.what();
  };
  json d = doc;
  d["accessors"][1]["componentType"] = 5125;
  refuse(d, "5125", "accessors[1].componentType: expected 5126");
  d = doc;
  d["accessors"][1]["count"] = 4000001;  // more than the buffer view holds
  refuse(d, "{\n      \"bufferView\": 1,\n", "accessors[1]: accessor runs past the end");
  d = doc;
  d["animations"][0]["samplers"][0]["input"] = 8642097531;
  refuse(d, "8642097531", "animations[0].samplers[0].input: accessors[8642097531] does not exist");
  d = doc;
  d["bufferViews"][0]["byteLength"] = 1u << 30;
  refuse(d, "{\n      \"buffer\": 0", "bufferViews[0]: buffer view runs past the end", false);
  d = doc;
  d["buffers"][0]["uri"] = "data:application/octet-stream;base64,@@@@";
  refuse(d, "\"data:", "invalid base64");
  d = doc;
  d["buffers"][0]["uri"] = "motion.bin";
  refuse(d, "\"motion.bin\"", "only base64 data URIs are read");
  d = doc;
  d["nodes"][0]["children"] = json::array({1, 0});
  {
    d["nodes"][0]["children"] = json::array({0});  // its own child
    const std::string t = d.dump(2);
    const InputError e = error_of(t, MotionFormat::Gltf, "t.gltf");
    EXPECT_EQ(e.line(), place_of(t, "\"children\": [\n        0").first + 1) << e.what();
    EXPECT_EQ(e.column(), 9u) << e.what();
    EXPECT_NE(e.message().find("nodes[0].children[0]: node 0 has two parents or is its own"),
              std::string::npos)
        << e.what();
  }
  // Syntax: a missing comma, at the place the parser stopped.
  const std::string text = render_gltf(in);
  std::string bad = text;
  const std::size_t at = bad.find("\"scene\": 0,");
  bad.erase(at + 10, 1);
  const InputError e = error_of(bad, MotionFormat::Gltf, "t.gltf");
  const auto [line, col] = place_of(bad, "\"scene\": 0");
  EXPECT_EQ(e.line(), line + 1) << e.what();  // the next member, where the comma was due
  EXPECT_NE(e.message().find("invalid JSON"), std::string::npos) << e.what();
}

TEST(EmitReader, BrokenJsonMotionIsRefusedAtTheValue) {
  const EmitInput in = crescent_case();
  const std::string text = render_json(in);
  auto refuse = [&](const std::string& bad, const std::string& needle, const std::string& what) {
    const InputError e = error_of(bad, MotionFormat::Json, "t.json");
    const auto [line, col] = place_of(bad, needle);
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.column(), col) << e.what();
    EXPECT_NE(e.message().find(what), std::string::npos) << e.what();
  };
  std::string bad = text;
  bad.replace(bad.find("\"relative\": true"), 16, "\"relative\": tru ");
  {
    const InputError e = error_of(bad, MotionFormat::Json, "t.json");
    const auto [line, col] = place_of(bad, "tru ");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_GE(e.column(), col) << e.what();  // where the parser stopped inside "tru "
    EXPECT_LE(e.column(), col + 3) << e.what();
    EXPECT_NE(e.message().find("invalid JSON"), std::string::npos) << e.what();
  }
  // A keyframe time not after the previous one: keyframe 2 gets keyframe 1's.
  json j = json::parse(text);
  const std::string t1 = format_double(j["keyframes"][1]["t"].get<double>());
  const std::string k2 = "{\"t\": " + format_double(j["keyframes"][2]["t"].get<double>()) + ",";
  bad = text;
  bad.replace(bad.find(k2), k2.size(), "{\"t\": " + t1 + "  ,");
  refuse(bad, t1 + "  ,", "keyframes[2].t: keyframe time is not after the previous one");
  // A non-unit quaternion.
  bad = text;
  const std::size_t q = bad.find("\"q\": [", bad.find("\"reason\"") + 1);
  bad.replace(q, 6, "\"q\": [2, ");
  EXPECT_NE(std::string(error_of(bad, MotionFormat::Json, "t.json").what()).find("keyframes[1].q"),
            std::string::npos);
  // A curve sample off the keyframes' curve.
  j["curve"]["samples"][5]["p"][0] = j["curve"]["samples"][5]["p"][0].get<double>() + 0.01;
  EXPECT_NE(std::string(error_of(j.dump(1), MotionFormat::Json, "t.json").what())
                .find("curve.samples[5].p: curve sample is 0.0"),
            std::string::npos);
  // A number too large for a double, at that number.
  bad = text;
  bad.replace(bad.find("\"relative\": true"), 16, "\"relative\": 1e999");
  refuse(bad, "1e999", "invalid JSON: number out of range");
  // Not our format; too deep.
  EXPECT_EQ(error_of("{\"format\": \"other\"}", MotionFormat::Json, "t.json").message(),
            "format: not a wandrec motion file (expected \"wandrec-motion\")");
  const InputError deep = error_of(std::string(100, '['), MotionFormat::Json, "t.json");
  EXPECT_EQ(deep.column(), 65u) << deep.what();
}

TEST(EmitReader, BrokenBvhIsRefusedAtItsLine) {
  EmitInput in = circle_case();
  const std::string text = render_bvh(in);
  const std::size_t motion_line = place_of(text, "MOTION").first;
  std::string bad = text;
  // Drop the last value of the first frame.
  const std::size_t first = bad.find('\n', bad.find("Frame Time:")) + 1;
  const std::size_t eol = bad.find('\n', first);
  bad.erase(bad.rfind(' ', eol), eol - bad.rfind(' ', eol));
  InputError e = error_of(bad, MotionFormat::Bvh, "t.bvh");
  EXPECT_EQ(e.line(), motion_line + 3) << e.what();
  EXPECT_NE(e.message().find("frame 0 has 5 values, expected 6"), std::string::npos) << e.what();
  // Fewer frames than declared.
  bad = text.substr(0, text.rfind('\n', text.size() - 2) + 1);
  e = error_of(bad, MotionFormat::Bvh, "t.bvh");
  EXPECT_NE(e.message().find("the file ends after"), std::string::npos) << e.what();
  bad = text;
  bad.replace(bad.find("Zrotation"), 9, "Wrotation");
  e = error_of(bad, MotionFormat::Bvh, "t.bvh");
  EXPECT_EQ(e.line(), place_of(text, "Zrotation").first);
  EXPECT_EQ(e.column(), place_of(text, "Zrotation").second);
  bad = text;
  bad.replace(bad.find("Frame Time: "), 12, "Frame Time: nan ");
  EXPECT_NE(std::string(error_of(bad, MotionFormat::Bvh, "t.bvh").what()).find("frame time"),
            std::string::npos);
}

TEST(EmitReader, FilesByExtension) {
  const auto dir = scratch_dir("files");
  const EmitInput in = sine_case();
  write_text(dir / "a.mrs", render_mrs(in));
  write_text(dir / "a.txt", render_mrs(in));
  EXPECT_EQ(read_motion_file(dir / "a.mrs").count, in.keyframes.size());
  try {
    read_motion_file(dir / "a.txt");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("unknown extension '.txt'"), std::string::npos) << e.what();
  }
  try {
    read_motion_file(dir / "missing.glb");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("no such file"), std::string::npos) << e.what();
  }
  std::filesystem::create_directory(dir / "d.json");
  EXPECT_THROW(read_motion_file(dir / "d.json"), InputError);
  EXPECT_THROW(pose_at(read_motion_file(dir / "a.mrs"), std::nan(""), Frame::Camera),
               std::invalid_argument);
}

}  // namespace
}  // namespace wandrec::emit::testing
