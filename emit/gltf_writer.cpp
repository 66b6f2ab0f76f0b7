// SPDX-License-Identifier: MIT
// render_gltf: a glTF 2.0 asset (one .gltf, buffer embedded as a base64 data
// URI) with one animated node: translation on a CUBICSPLINE sampler (glTF's
// Hermite form: in-tangent, value, out-tangent per keyframe, tangents are
// velocities, the same curve as our Bezier) and rotation on a LINEAR sampler
// (slerp). glTF stores metres, float32 and times from 0; the animated node
// sits under a frame node placed at the origin, so the scene shows world
// positions (origin + p for relative paths, p for absolute ones).
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "emit/emit.hpp"
#include "wandrec/version.hpp"

namespace wandrec::emit {

namespace {

static_assert(std::endian::native == std::endian::little, "glTF buffers are little-endian");

constexpr double kMetresPerMm = 1e-3;

// The binary buffer being built: little-endian float32 values.
class Blob {
 public:
  void add(float f) {
    char b[4];
    std::memcpy(b, &f, 4);
    data_.append(b, 4);
  }
  std::size_t size() const { return data_.size(); }
  const std::string& data() const { return data_; }

 private:
  std::string data_;
};

std::string base64(const std::string& in) {
  static const char* const k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const std::uint32_t n = (std::uint32_t(std::uint8_t(in[i])) << 16) |
                            (std::uint32_t(std::uint8_t(in[i + 1])) << 8) | std::uint8_t(in[i + 2]);
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += k[(n >> 6) & 63];
    out += k[n & 63];
  }
  if (i + 1 == in.size()) {
    const std::uint32_t n = std::uint32_t(std::uint8_t(in[i])) << 16;
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const std::uint32_t n =
        (std::uint32_t(std::uint8_t(in[i])) << 16) | (std::uint32_t(std::uint8_t(in[i + 1])) << 8);
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += k[(n >> 6) & 63];
    out += '=';
  }
  return out;
}

// A JSON number of a finite double, -0 written as 0 (as format_double does
// for the text outputs). nlohmann writes the shortest text that reads back
// to the same double.
double number(double v) {
  if (!std::isfinite(v)) throw std::domain_error("glTF: value is not finite");
  return v == 0.0 ? 0.0 : v;
}

// A JSON number of a float32 value: the double equal to it, whose shortest
// text reads back to the same float (so accessor min/max match the data).
double fnum(float f) {
  return number(static_cast<double>(f));
}

nlohmann::ordered_json vec3(const Eigen::Vector3d& v) {
  return nlohmann::ordered_json::array({number(v.x()), number(v.y()), number(v.z())});
}

// Segment k -> k+1 of our curve (pipeline/bezier.hpp) as the cubic
// polynomial it is, evaluated at method time tau without clamping: position
// and velocity (mm, mm/s).
void segment_cubic(const pipeline::Sample& k0, const pipeline::Sample& k1, double tau,
                   Eigen::Vector3d& p, Eigen::Vector3d& v) {
  const double T = k1.t - k0.t;
  const double u = (tau - k0.t) / T;
  const Eigen::Vector3d p1 = k0.p + k0.v * (T / 3.0);
  const Eigen::Vector3d p2 = k1.p - k1.v * (T / 3.0);
  const double a = 1.0 - u;
  p = a * a * a * k0.p + 3.0 * a * a * u * p1 + 3.0 * a * u * u * p2 + u * u * u * k1.p;
  v = (3.0 * a * a * (p1 - k0.p) + 6.0 * a * u * (p2 - p1) + 3.0 * u * u * (k1.p - p2)) / T;
}

}  // namespace

std::string render_gltf(const EmitInput& in) {
  const auto& K = in.keyframes;
  const std::size_t n = K.size();
  const bool cubic = n >= 2;  // CUBICSPLINE needs two keyframes; one is a STEP pose
  const double t_first = K.front().s.t;
  // The animated node hangs under a frame node at the origin; its data are
  // positions relative to the origin, which keeps them small for float32.
  const Eigen::Vector3d offset = in.relative ? Eigen::Vector3d::Zero() : in.origin;

  // glTF time 0 is the first keyframe. float32 cannot hold our keyframe
  // times exactly, so every segment is re-expressed on the float32 times
  // tau_k: value and tangents are our segment's cubic (extrapolated by at
  // most half a float32 step) at tau_k, which makes the glTF Hermite equal
  // our cubic on the shifted interval instead of a time-shifted copy of it.
  std::vector<float> tf(n);
  std::vector<Eigen::Vector3d> in_tan(n), value(n), out_tan(n);
  for (std::size_t k = 0; k < n; ++k) {
    tf[k] = static_cast<float>(K[k].s.t - t_first);
    const double tau = t_first + static_cast<double>(tf[k]);
    Eigen::Vector3d pl = K[k].s.p, vl = K[k].s.v, pr = K[k].s.p, vr = K[k].s.v;
    if (k > 0) segment_cubic(K[k - 1].s, K[k].s, tau, pl, vl);
    if (k + 1 < n) segment_cubic(K[k].s, K[k + 1].s, tau, pr, vr);
    in_tan[k] = (k > 0 ? vl : vr) * kMetresPerMm;
    out_tan[k] = (k + 1 < n ? vr : vl) * kMetresPerMm;
    value[k] = ((k + 1 < n ? pr : pl) - offset) * kMetresPerMm;
  }

  Blob blob;
  for (float t : tf) blob.add(t);
  const float tmin = tf.front(), tmax = tf.back();
  const std::size_t times_len = blob.size();
  for (std::size_t k = 0; k < n; ++k) {
    if (cubic) {
      for (int c = 0; c < 3; ++c) blob.add(static_cast<float>(in_tan[k][c]));
    }
    for (int c = 0; c < 3; ++c) blob.add(static_cast<float>(value[k][c]));
    if (cubic) {
      for (int c = 0; c < 3; ++c) blob.add(static_cast<float>(out_tan[k][c]));
    }
  }
  const std::size_t trans_len = blob.size() - times_len;
  // Rotation (x, y, z, w), signs made consistent so that neighbours have a
  // non-negative dot product: the same rotations, and any slerp then takes
  // the shorter arc as pipeline::evaluate does.
  Eigen::Quaterniond prev = K.front().s.q;
  for (const auto& k : K) {
    Eigen::Quaterniond q = k.s.q.normalized();
    if (prev.dot(q) < 0.0) q.coeffs() = -q.coeffs();
    prev = q;
    blob.add(static_cast<float>(q.x()));
    blob.add(static_cast<float>(q.y()));
    blob.add(static_cast<float>(q.z()));
    blob.add(static_cast<float>(q.w()));
  }
  const std::size_t rot_len = blob.size() - times_len - trans_len;

  const Eigen::Vector3d origin_m = in.origin * kMetresPerMm;
  const Eigen::Vector3d& p0_m = value.front();
  const auto& q0 = K.front().s.q;
  const int node = 1;
  using Json = nlohmann::ordered_json;  // members in the order a reader expects them
  const Json extras = {{"name", in.name},
                       {"source", in.source},
                       {"units", "glTF metres and seconds; recorded in mm"},
                       {"origin_mm", vec3(in.origin)},
                       {"relative", in.relative},
                       {"time_offset_s", number(t_first)}};
  const Json nodes = Json::array(
      {{{"name", in.name + "_origin"},
        {"translation", vec3(origin_m)},
        {"children", Json::array({node})}},
       {{"name", in.name},
        {"translation",
         Json::array({fnum(static_cast<float>(p0_m.x())), fnum(static_cast<float>(p0_m.y())),
                      fnum(static_cast<float>(p0_m.z()))})},
        {"rotation",
         Json::array({number(q0.x()), number(q0.y()), number(q0.z()), number(q0.w())})}}});
  const Json samplers =
      Json::array({{{"input", 0}, {"output", 1}, {"interpolation", cubic ? "CUBICSPLINE" : "STEP"}},
                   {{"input", 0}, {"output", 2}, {"interpolation", cubic ? "LINEAR" : "STEP"}}});
  const Json channels =
      Json::array({{{"sampler", 0}, {"target", {{"node", node}, {"path", "translation"}}}},
                   {{"sampler", 1}, {"target", {{"node", node}, {"path", "rotation"}}}}});
  constexpr int kFloat = 5126;  // componentType FLOAT
  const Json accessors =
      Json::array({{{"bufferView", 0},
                    {"componentType", kFloat},
                    {"count", n},
                    {"type", "SCALAR"},
                    {"min", Json::array({fnum(tmin)})},
                    {"max", Json::array({fnum(tmax)})}},
                   {{"bufferView", 1},
                    {"componentType", kFloat},
                    {"count", cubic ? 3 * n : n},
                    {"type", "VEC3"}},
                   {{"bufferView", 2}, {"componentType", kFloat}, {"count", n}, {"type", "VEC4"}}});
  const Json views = Json::array(
      {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", times_len}},
       {{"buffer", 0}, {"byteOffset", times_len}, {"byteLength", trans_len}},
       {{"buffer", 0}, {"byteOffset", times_len + trans_len}, {"byteLength", rot_len}}});
  const Json doc = {
      {"asset", {{"version", "2.0"}, {"generator", std::string("wandrec ") + wandrec::kVersion}}},
      {"extras", extras},
      {"scene", 0},
      {"scenes", Json::array({{{"name", in.name}, {"nodes", Json::array({0})}}})},
      {"nodes", nodes},
      {"animations",
       Json::array({{{"name", in.name}, {"samplers", samplers}, {"channels", channels}}})},
      {"accessors", accessors},
      {"bufferViews", views},
      {"buffers",
       Json::array({{{"byteLength", blob.size()},
                     {"uri", "data:application/octet-stream;base64," + base64(blob.data())}}})}};
  return doc.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

}  // namespace wandrec::emit
