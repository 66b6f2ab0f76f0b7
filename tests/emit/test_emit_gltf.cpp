// SPDX-License-Identifier: MIT
// The glTF output: the Khronos validator reports zero errors, and the
// CUBICSPLINE formula of the glTF 2.0 specification (Appendix C), evaluated
// on the float32 data read back from the file, reproduces our curve within
// 1e-4 mm; rotation (LINEAR = slerp) within 1e-5 rad.
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>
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
  int node = -1;
  json doc;
};

GltfAnimation read_gltf(const std::string& text) {
  GltfAnimation a;
  a.doc = json::parse(text);
  const auto& d = a.doc;
  const std::string uri = d["buffers"][0]["uri"];
  const std::string prefix = "data:application/octet-stream;base64,";
  EXPECT_EQ(uri.rfind(prefix, 0), 0u);
  const std::string bin = base64_decode(std::string_view(uri).substr(prefix.size()));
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

TEST(EmitGltf, ValidatorReportsNoErrors) {
  auto cases = all_cases();
  auto single = sine_case();
  single.name = "single_pose";
  single.keyframes.resize(1);
  cases.push_back(single);
  const auto dir = scratch_dir("cases");
  std::vector<std::filesystem::path> files;
  for (const auto& in : cases) files.push_back(emit_files(in, {Format::Gltf}, dir)[0]);
  const auto issues = validate(files);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& is = issues[i];
    ASSERT_TRUE(is.contains("numErrors")) << cases[i].name << ": " << is.dump();
    EXPECT_EQ(is["numErrors"].get<int>(), 0) << cases[i].name << ": " << is.dump(2);
    EXPECT_EQ(is["numWarnings"].get<int>(), 0) << cases[i].name << ": " << is.dump(2);
  }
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
    const auto a = read_gltf(render_gltf(in));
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
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(nodes[0]["translation"][c].get<double>() * 1000.0, in.origin[c], 1e-9);
    }
    const double t_first = in.keyframes.front().s.t;
    EXPECT_EQ(a.doc["extras"]["time_offset_s"].get<double>(), t_first);
    const Eigen::Vector3d offset = in.relative ? Eigen::Vector3d::Zero() : in.origin;
    double ep = 0, eq = 0;
    for (double t : probe_times(in)) {
      const auto c = pipeline::evaluate(in.keyframes, t);
      ep = std::max(ep, (spec_cubic(a, t - t_first) * 1000.0 + offset - c.p).norm());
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

TEST(EmitGltf, ComparisonDetectsUnscaledTangents) {
  const auto in = circle_case();
  const auto a = read_gltf(render_gltf(in));
  double e = 0;
  for (double t : probe_times(in)) {
    e = std::max(e,
                 (spec_cubic(a, t, false) * 1000.0 - pipeline::evaluate(in.keyframes, t).p).norm());
  }
  EXPECT_GT(e, 1.0);  // forgetting td is visible by far
}

}  // namespace
}  // namespace wandrec::emit::testing
