// SPDX-License-Identifier: MIT
// The glTF output: the Khronos validator reports zero errors, warnings and
// infos on .gltf and .glb, and the CUBICSPLINE formula of the glTF 2.0
// specification (Appendix C), evaluated on the float32 data read back from
// the file, reproduces our curve (turned to +Y up) within 1e-4 mm; rotation
// (LINEAR = slerp) within 1e-5 rad. The baked LINEAR samplers stay within
// the bake error gltf_bake_error reports. GLB layout, names, extras, mesh
// and the float32 number text are checked on the file's bytes.
#include <gtest/gtest.h>

#include <charconv>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

#include "cases.hpp"
#include "emit/emit.hpp"
#include "helpers.hpp"
#include "pipeline/bezier.hpp"

namespace wandrec::emit::testing {
namespace {

using nlohmann::json;

// The validator's issue summary of each file (one node process for all).
std::vector<json> validate(const std::vector<std::filesystem::path>& files) {
  const std::string script = std::string(WANDREC_SOURCE_DIR) + "/tests/emit/validate_gltf.js";
  std::string cmd = shell_quote(WANDREC_NODE) + " " + shell_quote(script) + " " +
                    shell_quote(WANDREC_GLTF_VALIDATOR_PREFIX);
  for (const auto& f : files) cmd += " " + shell_quote(f.string());
  const auto r = run_command(cmd);
  EXPECT_EQ(r.status, 0) << r.out;
  std::vector<json> out;
  std::istringstream lines(r.out);
  for (std::string line; std::getline(lines, line);) out.push_back(json::parse(line));
  EXPECT_EQ(out.size(), files.size()) << r.out;
  out.resize(files.size(), json::object());
  return out;
}

std::string base64_decode(std::string_view in) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  unsigned buf = 0;
  int bits = 0;
  for (char c : in) {
    const int v = val(c);
    if (v < 0) break;
    buf = (buf << 6) | static_cast<unsigned>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((buf >> bits) & 0xff);
    }
  }
  return out;
}

// The animation read back from the .gltf: float32 data widened to double.
struct GltfAnimation {
  std::vector<double> times;
  std::vector<Eigen::Vector3d> trans;  // in, value, out per keyframe (metres)
  std::vector<Eigen::Vector4d> rot;    // x y z w
  std::string trans_interp, rot_interp;
  int trans_values = 1;  // outputs per time: 3 for CUBICSPLINE
  int node = -1;
  json doc;
};

std::uint32_t u32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<std::uint8_t>(b[at + i]);
  return v;
}

// The JSON and BIN chunks of a GLB, with its layout checked (glTF 2.0
// "Binary glTF Layout": header, 4-byte aligned chunks, JSON padded with
// spaces, BIN with zeros).
std::pair<std::string, std::string> glb_chunks(const std::string& b) {
  EXPECT_GE(b.size(), 28u);
  if (b.size() < 28) return {};
  EXPECT_EQ(b.substr(0, 4), "glTF");
  EXPECT_EQ(u32(b, 4), 2u);
  EXPECT_EQ(u32(b, 8), b.size());
  const std::uint32_t jl = u32(b, 12);
  EXPECT_EQ(u32(b, 16), 0x4E4F534Au);
  EXPECT_EQ(jl % 4, 0u);
  const std::string js = b.substr(20, jl);
  const std::size_t at = 20 + jl;
  const std::uint32_t bl = u32(b, at);
  EXPECT_EQ(u32(b, at + 4), 0x004E4942u);
  EXPECT_EQ(bl % 4, 0u);
  EXPECT_EQ(at + 8 + bl, b.size());
  const std::string bin = b.substr(at + 8, bl);
  const std::size_t end = js.find_last_not_of(' ');
  EXPECT_EQ(js.substr(end + 1), std::string(jl - end - 1, ' '));
  return {js, bin};
}

GltfAnimation read_gltf(const std::string& text) {
  GltfAnimation a;
  std::string bin;
  if (text.substr(0, 4) == "glTF") {
    auto [js, b] = glb_chunks(text);
    a.doc = json::parse(js);
    bin = b;
    EXPECT_FALSE(a.doc["buffers"][0].contains("uri"));
    EXPECT_LE(a.doc["buffers"][0]["byteLength"].get<std::size_t>(), bin.size());
    EXPECT_GT(a.doc["buffers"][0]["byteLength"].get<std::size_t>() + 4, bin.size());
    bin.resize(a.doc["buffers"][0]["byteLength"].get<std::size_t>());
  } else {
    a.doc = json::parse(text);
    const std::string uri = a.doc["buffers"][0]["uri"];
    const std::string prefix = "data:application/octet-stream;base64,";
    EXPECT_EQ(uri.rfind(prefix, 0), 0u);
    bin = base64_decode(std::string_view(uri).substr(prefix.size()));
  }
  const auto& d = a.doc;
  EXPECT_EQ(bin.size(), d["buffers"][0]["byteLength"].get<std::size_t>());
  auto floats = [&](int accessor) {
    const auto& acc = d["accessors"][accessor];
    const auto& view = d["bufferViews"][acc["bufferView"].get<int>()];
    const std::size_t comps = acc["type"] == "SCALAR" ? 1 : acc["type"] == "VEC3" ? 3 : 4;
    const std::size_t n = acc["count"].get<std::size_t>() * comps;
    std::vector<double> out(n);
    for (std::size_t i = 0; i < n; ++i) {
      float f;
      std::memcpy(&f, bin.data() + view["byteOffset"].get<std::size_t>() + 4 * i, 4);
      out[i] = f;
    }
    return out;
  };
  const auto& anim = d["animations"][0];
  for (const auto& ch : anim["channels"]) {
    const auto& smp = anim["samplers"][ch["sampler"].get<int>()];
    a.node = ch["target"]["node"];
    a.times = floats(smp["input"]);
    const auto out = floats(smp["output"]);
    if (ch["target"]["path"] == "translation") {
      a.trans_interp = smp["interpolation"];
      for (std::size_t i = 0; i + 2 < out.size(); i += 3)
        a.trans.emplace_back(out[i], out[i + 1], out[i + 2]);
      a.trans_values = smp["interpolation"] == "CUBICSPLINE" ? 3 : 1;
    } else {
      a.rot_interp = smp["interpolation"];
      for (std::size_t i = 0; i + 3 < out.size(); i += 4)
        a.rot.emplace_back(out[i], out[i + 1], out[i + 2], out[i + 3]);
    }
  }
  return a;
}

// glTF 2.0 Appendix C, cubic spline: with td = t_{k+1} - t_k and
// s = (t - t_k) / td, p(s) = (2s^3 - 3s^2 + 1) v_k + td (s^3 - 2s^2 + s) b_k
//   + (-2s^3 + 3s^2) v_{k+1} + td (s^3 - s^2) a_{k+1}, where a, v, b are the
// in-tangent, value and out-tangent; outside the input range the end value.
// `scale_tangents` = false evaluates the formula wrongly (no td) to show the
// comparison can fail.
Eigen::Vector3d spec_cubic(const GltfAnimation& a, double t, bool scale_tangents = true) {
  const auto& T = a.times;
  const std::size_t n = T.size();
  if (t <= T.front()) return a.trans[1];
  if (t >= T.back()) return a.trans[3 * (n - 1) + 1];
  std::size_t k = 0;
  while (k + 2 < n && T[k + 1] <= t) ++k;
  const double td = T[k + 1] - T[k];
  const double s = (t - T[k]) / td, s2 = s * s, s3 = s2 * s;
  const double m = scale_tangents ? td : 1.0;
  return (2 * s3 - 3 * s2 + 1) * a.trans[3 * k + 1] + m * (s3 - 2 * s2 + s) * a.trans[3 * k + 2] +
         (-2 * s3 + 3 * s2) * a.trans[3 * (k + 1) + 1] + m * (s3 - s2) * a.trans[3 * (k + 1)];
}

// glTF LINEAR translation: linear interpolation of the values.
Eigen::Vector3d spec_linear(const GltfAnimation& a, double t) {
  const auto& T = a.times;
  if (t <= T.front()) return a.trans.front();
  if (t >= T.back()) return a.trans.back();
  std::size_t k = 0;
  while (k + 2 < T.size() && T[k + 1] <= t) ++k;
  const double u = (t - T[k]) / (T[k + 1] - T[k]);
  return (1 - u) * a.trans[k] + u * a.trans[k + 1];
}

// The curve at method time t in glTF's frame: position in mm relative to
// the origin node, orientation.
struct YUp {
  Eigen::Vector3d p;
  Eigen::Quaterniond q;
};
YUp curve_yup(const EmitInput& in, double t) {
  const auto c = pipeline::evaluate(in.keyframes, t);
  const Eigen::Matrix3d C = yup_from_input(in.frame);
  const Eigen::Vector3d offset = in.relative ? Eigen::Vector3d::Zero() : in.origin;
  return {C * (c.p - offset), Eigen::Quaterniond(C) * c.q};
}

// glTF LINEAR rotation: spherical linear interpolation of the unit quaternions.
Eigen::Quaterniond spec_slerp(const GltfAnimation& a, double t) {
  const auto& T = a.times;
  auto q_of = [&](std::size_t i) {
    return Eigen::Quaterniond(a.rot[i][3], a.rot[i][0], a.rot[i][1], a.rot[i][2]);
  };
  if (t <= T.front()) return q_of(0);
  if (t >= T.back()) return q_of(T.size() - 1);
  std::size_t k = 0;
  while (k + 2 < T.size() && T[k + 1] <= t) ++k;
  const double u = (t - T[k]) / (T[k + 1] - T[k]);
  Eigen::Vector4d q0 = a.rot[k], q1 = a.rot[k + 1];
  double d = q0.dot(q1);
  if (d < 0) {
    q1 = -q1;
    d = -d;
  }
  Eigen::Vector4d q;
  if (d > 1 - 1e-12) {
    q = (1 - u) * q0 + u * q1;
  } else {
    const double th = std::acos(d);
    q = (std::sin((1 - u) * th) * q0 + std::sin(u * th) * q1) / std::sin(th);
  }
  q.normalize();
  return Eigen::Quaterniond(q[3], q[0], q[1], q[2]);
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return 2 * std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized()))));
}

// Every case as .gltf and .glb, cubic and baked, camera and world frame.
std::vector<EmitInput> variants() {
  auto cases = all_cases();
  auto single = sine_case();
  single.name = "single_pose";
  single.keyframes.resize(1);
  cases.push_back(single);
  std::vector<EmitInput> out;
  for (auto in : cases) {
    out.push_back(in);
    in.name += "-baked";
    in.gltf_sampling = GltfSampling{60.0};
    in.frame = Frame::World;
    out.push_back(in);
  }
  return out;
}

TEST(EmitGltf, ValidatorReportsNoIssues) {
  const auto cases = variants();
  const auto dir = scratch_dir("cases");
  std::vector<std::filesystem::path> files;
  std::vector<std::string> labels;
  for (const auto& in : cases) {
    for (const auto& f : emit_files(in, {Format::Gltf, Format::Glb}, dir)) {
      files.push_back(f);
      labels.push_back(f.filename().string());
    }
  }
  const auto issues = validate(files);
  for (std::size_t i = 0; i < files.size(); ++i) {
    const auto& is = issues[i];
    ASSERT_TRUE(is.contains("numErrors")) << labels[i] << ": " << is.dump();
    EXPECT_EQ(is["numErrors"].get<int>(), 0) << labels[i] << ": " << is.dump(2);
    EXPECT_EQ(is["numWarnings"].get<int>(), 0) << labels[i] << ": " << is.dump(2);
    EXPECT_EQ(is["numInfos"].get<int>(), 0) << labels[i] << ": " << is.dump(2);
  }
  std::printf("validator: %zu files, 0 errors, 0 warnings, 0 infos expected\n", files.size());
}

TEST(EmitGltf, ValidatorCatchesABrokenFile) {
  // Proof that the validator really runs: wrong accessor max.
  auto j = json::parse(render_gltf(sine_case()));
  j["accessors"][0]["max"][0] = 1000.0;
  const auto dir = scratch_dir("broken");
  write_text(dir / "broken.gltf", j.dump());
  const auto issues = validate({dir / "broken.gltf"})[0];
  ASSERT_TRUE(issues.contains("numErrors")) << issues.dump();
  EXPECT_GT(issues["numErrors"].get<int>(), 0) << issues.dump(2);
}

TEST(EmitGltf, CubicSplineOfTheSpecReproducesTheCurve) {
  double worst_p = 0, worst_q = 0;
  for (const auto& in : all_cases()) {
    const auto a = read_gltf(render_glb(in));
    EXPECT_EQ(a.trans_interp, "CUBICSPLINE");
    EXPECT_EQ(a.rot_interp, "LINEAR");
    ASSERT_EQ(a.times.size(), in.keyframes.size());
    ASSERT_EQ(a.trans.size(), 3 * in.keyframes.size());
    ASSERT_EQ(a.rot.size(), in.keyframes.size());
    // Node layout: the animated node under a frame node at the origin
    // (metres); its data are relative to the origin, glTF time 0 is the
    // first keyframe.
    const auto& nodes = a.doc["nodes"];
    ASSERT_EQ(a.node, 1);
    EXPECT_EQ(nodes[0]["children"][0].get<int>(), 1);
    const Eigen::Vector3d origin_yup = yup_from_input(in.frame) * in.origin;
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(nodes[0]["translation"][c].get<double>() * 1000.0, origin_yup[c], 1e-9);
    }
    const double t_first = in.keyframes.front().s.t;
    double ep = 0, eq = 0;
    for (double t : probe_times(in)) {
      const auto c = curve_yup(in, t);
      ep = std::max(ep, (spec_cubic(a, t - t_first) * 1000.0 - c.p).norm());
      eq = std::max(eq, angle_between(spec_slerp(a, t - t_first), c.q));
    }
    EXPECT_LT(ep, 1e-4) << in.name;
    EXPECT_LT(eq, 1e-5) << in.name;
    worst_p = std::max(worst_p, ep);
    worst_q = std::max(worst_q, eq);
  }
  std::printf("glTF spec CUBICSPLINE vs curve: max %.3g mm; rotation max %.3g rad\n", worst_p,
              worst_q);
}

TEST(EmitGltf, YUpConversionOfBothFrames) {
  // A point 1 m above the floor in the world frame (+Z up) is 1 m up in
  // glTF (+Y); the camera's y axis points down, so camera y = -1 m is up.
  EXPECT_TRUE(
      (yup_from_input(Frame::World) * Eigen::Vector3d(0, 0, 1)).isApprox(Eigen::Vector3d(0, 1, 0)));
  EXPECT_TRUE((yup_from_input(Frame::Camera) * Eigen::Vector3d(0, -1, 0))
                  .isApprox(Eigen::Vector3d(0, 1, 0)));
  for (Frame f : {Frame::World, Frame::Camera}) {
    EXPECT_NEAR(yup_from_input(f).determinant(), 1.0, 1e-15);  // right-handed stays
    // A world-frame crescent in the XY plane (floor) lies in glTF's XZ plane.
    auto in = crescent_case();
    in.frame = f;
    const auto a = read_gltf(render_gltf(in));
    double y_span = 0, z_span = 0;
    for (std::size_t k = 1; k < a.trans.size(); k += 3) {
      y_span = std::max(y_span, std::abs(a.trans[k].y() - a.trans[1].y()));
      z_span = std::max(z_span, std::abs(a.trans[k].z() - a.trans[1].z()));
    }
    if (f == Frame::World) {
      EXPECT_LT(y_span, 0.011);  // the 5 mm wobble in z only
      EXPECT_GT(z_span, 0.1);
    } else {
      EXPECT_GT(y_span, 0.1);  // camera: the XY plane faces the viewer
      EXPECT_LT(z_span, 0.011);
    }
  }
}

TEST(EmitGltf, BakedLinearStaysWithinTheReportedBakeError) {
  for (auto in : all_cases()) {
    in.gltf_sampling = GltfSampling{60.0};
    const auto a = read_gltf(render_glb(in));
    EXPECT_EQ(a.trans_interp, "LINEAR");
    EXPECT_EQ(a.rot_interp, "LINEAR");
    const BakeError e = gltf_bake_error(in);
    ASSERT_EQ(a.times.size(), e.samples);
    const double t_first = in.keyframes.front().s.t, t_last = in.keyframes.back().s.t;
    EXPECT_EQ(e.samples, static_cast<std::size_t>(std::ceil((t_last - t_first) * 60.0 - 1e-9)) + 1)
        << in.name;
    double ep = 0, eq = 0;
    for (double t : probe_times(in)) {
      const auto c = curve_yup(in, t);
      ep = std::max(ep, (spec_linear(a, t - t_first) * 1000.0 - c.p).norm());
      eq = std::max(eq, angle_between(spec_slerp(a, t - t_first), c.q) * 180 / 3.141592653589793);
    }
    // The report samples 16 instants per interval, the probes elsewhere:
    // the same error within a few per cent.
    EXPECT_LT(ep, 1.05 * e.position_max_mm + 1e-4) << in.name;
    EXPECT_GT(ep, 0.5 * e.position_max_mm) << in.name;
    EXPECT_LT(eq, 1.1 * e.rotation_max_deg + 1e-4) << in.name;
    // The experiments' paths (hand speeds) stay within 0.05 mm at 60 Hz;
    // the random curves turn far faster than a hand, and a bounce's corner
    // falls between two bake samples.
    if (in.name.rfind("exp", 0) == 0) {
      EXPECT_LT(e.position_max_mm, 0.05) << in.name;
    }
    EXPECT_GT(e.position_max_mm, 1e-4) << in.name;  // a bake is not exact
    std::printf("%s: bake 60 Hz: %zu samples, max %.3g mm (probes %.3g), rms %.3g mm, %.3g deg\n",
                in.name.c_str(), e.samples, e.position_max_mm, ep, e.position_rms_mm,
                e.rotation_max_deg);
  }
}

TEST(EmitGltf, NamesExtrasAndTimeOffset) {
  auto in = crescent_case();
  in.start_time_s = 1234.5;
  in.keyframes.front().s.t = 0.25;  // the take starts before the first keyframe
  const auto a = read_gltf(render_glb(in));
  const auto& d = a.doc;
  EXPECT_EQ(d["scenes"][0]["name"], in.name + "-scene");
  EXPECT_EQ(d["nodes"][1]["name"], in.name);
  EXPECT_EQ(d["nodes"][0]["name"], in.name + "-origin");
  std::set<std::string> names;
  std::size_t count = 0;
  for (const char* group : {"scenes", "nodes", "meshes"}) {
    for (const auto& x : d[group]) {
      names.insert(x["name"].get<std::string>());
      ++count;
    }
  }
  EXPECT_EQ(names.size(), count);  // no name shared
  EXPECT_FALSE(d.contains("extras"));
  for (const json* x : {&d["scenes"][0], &d["nodes"][1]}) {
    const auto& e = (*x)["extras"];
    EXPECT_EQ(e["time_offset_s"].get<double>(), 1234.75);
    EXPECT_EQ(e["first_keyframe_s"].get<double>(), 0.25);
    EXPECT_EQ(e["axes"].get<std::string>().rfind("+Y up, right-handed", 0), 0u);
    EXPECT_EQ(e["units"].get<std::string>().rfind("metres", 0), 0u);
    EXPECT_EQ(e["input_frame"], "camera");
    EXPECT_EQ(e["name"], in.name);
  }
}

TEST(EmitGltf, CubeMeshHasTheEdgeAndAColourPerTag) {
  auto in = sine_case();
  in.mesh.edge_mm = 64.0;
  in.mesh.face_ids = {10, 11, 12, 13, 14, -1};
  const auto a = read_gltf(render_gltf(in));
  const auto& d = a.doc;
  ASSERT_EQ(d["nodes"][1]["mesh"], 0);
  const auto& prims = d["meshes"][0]["primitives"];
  ASSERT_EQ(prims.size(), 6u);
  std::set<std::vector<double>> colours;
  for (std::size_t f = 0; f < 6; ++f) {
    const auto& acc = d["accessors"][prims[f]["attributes"]["POSITION"].get<int>()];
    const int axis = static_cast<int>(f / 2);
    const double face = f % 2 ? -0.032 : 0.032;
    EXPECT_FLOAT_EQ(acc["min"][axis].get<double>(), face);
    EXPECT_FLOAT_EQ(acc["max"][axis].get<double>(), face);
    EXPECT_FLOAT_EQ(acc["min"][(axis + 1) % 3].get<double>(), -0.032);
    EXPECT_FLOAT_EQ(acc["max"][(axis + 1) % 3].get<double>(), 0.032);
    const auto& m = d["materials"][prims[f]["material"].get<int>()];
    colours.insert(m["pbrMetallicRoughness"]["baseColorFactor"].get<std::vector<double>>());
    const int id = in.mesh.face_ids[f];
    const Eigen::Vector3d rgb = tag_colour(id);
    EXPECT_FLOAT_EQ(m["pbrMetallicRoughness"]["baseColorFactor"][0].get<double>(), rgb.x());
    EXPECT_NE(m["name"].get<std::string>().find(id >= 0 ? "tag" + std::to_string(id) : "face"),
              std::string::npos);
  }
  EXPECT_EQ(colours.size(), 6u);
  in.gltf_mesh = false;
  const auto b = read_gltf(render_gltf(in));
  EXPECT_FALSE(b.doc.contains("meshes"));
  EXPECT_FALSE(b.doc["nodes"][1].contains("mesh"));
}

// Every float32 value in the JSON (accessor bounds, node pose, colours) is
// written as std::to_chars(float)'s shortest text.
TEST(EmitGltf, Float32ValuesAreWrittenAsTheShortestFloatText) {
  auto in = crescent_case();
  in.gltf_sampling = GltfSampling{60.0};
  const std::string text = render_gltf(in);
  const json d = json::parse(text);
  std::vector<double> values;
  for (const auto& acc : d["accessors"]) {
    for (const char* k : {"min", "max"}) {
      if (acc.contains(k))
        for (const auto& v : acc[k]) values.push_back(v);
    }
  }
  for (const char* k : {"translation", "rotation"}) {
    for (const auto& v : d["nodes"][1][k]) values.push_back(v);
  }
  for (const auto& m : d["materials"]) {
    for (const auto& v : m["pbrMetallicRoughness"]["baseColorFactor"]) values.push_back(v);
  }
  ASSERT_GT(values.size(), 40u);
  for (double v : values) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<float>(v));
    std::string want(buf, r.ptr);
    if (want == "-0") want = "0";
    if (want.find_first_of(".e") == std::string::npos) want += ".0";  // JSON's 6.0 for 6
    const std::string have = json(v).dump();
    EXPECT_EQ(have, want);
  }
}

TEST(EmitGltf, ComparisonDetectsUnscaledTangents) {
  const auto in = circle_case();
  const auto a = read_gltf(render_gltf(in));
  double e = 0;
  for (double t : probe_times(in)) {
    e = std::max(e, (spec_cubic(a, t, false) * 1000.0 - curve_yup(in, t).p).norm());
  }
  EXPECT_GT(e, 1.0);  // forgetting td is visible by far
}

}  // namespace
}  // namespace wandrec::emit::testing
