// render_gltf: a glTF 2.0 asset (one .gltf, buffer embedded as a base64 data
// URI) with one animated node: translation on a CUBICSPLINE sampler (glTF's
// Hermite form: in-tangent, value, out-tangent per keyframe, tangents are
// velocities, the same curve as our Bezier) and rotation on a LINEAR sampler
// (slerp). glTF stores metres, float32 and times from 0; the animated node
// sits under a frame node placed at the origin, so the scene shows world
// positions (origin + p for relative paths, p for absolute ones).
#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

#include "emit/emit.hpp"
#include "emit/text.hpp"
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

// JSON number of a float32 value: the shortest text of the double equal to
// it, which reads back to the same float (so accessor min/max match the data).
std::string fnum(float f) {
  return detail::num(static_cast<double>(f));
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

  using detail::json_string;
  using detail::num;
  const Eigen::Vector3d origin_m = in.origin * kMetresPerMm;
  const Eigen::Vector3d& p0_m = value.front();
  const auto& q0 = K.front().s.q;
  const std::size_t node = 1;
  std::string o;
  o += "{\n";
  o += "  \"asset\": {\"version\": \"2.0\", \"generator\": " +
       json_string(std::string("wandrec ") + wandrec::kVersion) + "},\n";
  o += "  \"extras\": {\"name\": " + json_string(in.name) +
       ", \"source\": " + json_string(in.source) +
       ", \"units\": \"glTF metres and seconds; recorded in mm\", \"origin_mm\": [" +
       detail::join3(in.origin) + "], \"relative\": " + (in.relative ? "true" : "false") +
       ", \"time_offset_s\": " + num(t_first) + "},\n";
  o += "  \"scene\": 0,\n";
  o += "  \"scenes\": [{\"name\": " + json_string(in.name) + ", \"nodes\": [0]}],\n";
  o += "  \"nodes\": [\n";
  o += "    {\"name\": " + json_string(in.name + "_origin") + ", \"translation\": [" +
       detail::join3(origin_m) + "], \"children\": [1]},\n";
  o += "    {\"name\": " + json_string(in.name) + ", \"translation\": [" +
       fnum(static_cast<float>(p0_m.x())) + ", " + fnum(static_cast<float>(p0_m.y())) + ", " +
       fnum(static_cast<float>(p0_m.z())) + "], \"rotation\": [" + num(q0.x()) + ", " +
       num(q0.y()) + ", " + num(q0.z()) + ", " + num(q0.w()) + "]}\n";
  o += "  ],\n";
  o += "  \"animations\": [{\"name\": " + json_string(in.name) + ",\n";
  o += "    \"samplers\": [\n";
  o += std::string("      {\"input\": 0, \"output\": 1, \"interpolation\": \"") +
       (cubic ? "CUBICSPLINE" : "STEP") + "\"},\n";
  o += std::string("      {\"input\": 0, \"output\": 2, \"interpolation\": \"") +
       (cubic ? "LINEAR" : "STEP") + "\"}\n";
  o += "    ],\n";
  o += "    \"channels\": [\n";
  o += "      {\"sampler\": 0, \"target\": {\"node\": " + std::to_string(node) +
       ", \"path\": \"translation\"}},\n";
  o += "      {\"sampler\": 1, \"target\": {\"node\": " + std::to_string(node) +
       ", \"path\": \"rotation\"}}\n";
  o += "    ]\n";
  o += "  }],\n";
  o += "  \"accessors\": [\n";
  o += "    {\"bufferView\": 0, \"componentType\": 5126, \"count\": " + std::to_string(n) +
       ", \"type\": \"SCALAR\", \"min\": [" + fnum(tmin) + "], \"max\": [" + fnum(tmax) + "]},\n";
  o += "    {\"bufferView\": 1, \"componentType\": 5126, \"count\": " +
       std::to_string(cubic ? 3 * n : n) + ", \"type\": \"VEC3\"},\n";
  o += "    {\"bufferView\": 2, \"componentType\": 5126, \"count\": " + std::to_string(n) +
       ", \"type\": \"VEC4\"}\n";
  o += "  ],\n";
  o += "  \"bufferViews\": [\n";
  o += "    {\"buffer\": 0, \"byteOffset\": 0, \"byteLength\": " + std::to_string(times_len) +
       "},\n";
  o += "    {\"buffer\": 0, \"byteOffset\": " + std::to_string(times_len) +
       ", \"byteLength\": " + std::to_string(trans_len) + "},\n";
  o += "    {\"buffer\": 0, \"byteOffset\": " + std::to_string(times_len + trans_len) +
       ", \"byteLength\": " + std::to_string(rot_len) + "}\n";
  o += "  ],\n";
  o += "  \"buffers\": [{\"byteLength\": " + std::to_string(blob.size()) +
       ", \"uri\": \"data:application/octet-stream;base64," + base64(blob.data()) + "\"}]\n";
  o += "}\n";
  return o;
}

}  // namespace wandrec::emit
