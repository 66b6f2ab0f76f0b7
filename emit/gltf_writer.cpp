// render_gltf: a glTF 2.0 asset (one .gltf, buffer embedded as a base64 data
// URI) with one animated node: translation on a CUBICSPLINE sampler (glTF's
// Hermite form: in-tangent, value, out-tangent per keyframe, tangents are
// velocities, the same curve as our Bezier) and rotation on a LINEAR sampler
// (slerp). glTF stores metres and float32; the node sits under an origin
// node when the positions are relative.
#include <bit>
#include <cstdint>
#include <cstring>

#include "emit/emit.hpp"
#include "emit/text.hpp"
#include "wandrec/version.hpp"

namespace wandrec::emit {

namespace {

static_assert(std::endian::native == std::endian::little, "glTF buffers are little-endian");

constexpr double kMetresPerMm = 1e-3;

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

}  // namespace

std::string render_gltf(const EmitInput& in) {
  const auto& K = in.keyframes;
  const std::size_t n = K.size();
  const bool cubic = n >= 2;  // CUBICSPLINE needs two keyframes; one is a STEP pose

  Blob blob;
  float tmin = 0, tmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float t = static_cast<float>(K[i].s.t);
    if (i == 0) tmin = t;
    tmax = t;
    blob.add(t);
  }
  const std::size_t times_len = blob.size();
  for (const auto& k : K) {
    const Eigen::Vector3d p = k.s.p * kMetresPerMm;
    const Eigen::Vector3d v = k.s.v * kMetresPerMm;
    if (cubic) {
      for (int c = 0; c < 3; ++c) blob.add(static_cast<float>(v[c]));  // in-tangent
    }
    for (int c = 0; c < 3; ++c) blob.add(static_cast<float>(p[c]));  // value
    if (cubic) {
      for (int c = 0; c < 3; ++c) blob.add(static_cast<float>(v[c]));  // out-tangent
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
  const Eigen::Vector3d p0_m = K.front().s.p * kMetresPerMm;
  const auto& q0 = K.front().s.q;
  const std::size_t node = in.relative ? 1 : 0;
  std::string o;
  o += "{\n";
  o += "  \"asset\": {\"version\": \"2.0\", \"generator\": " +
       json_string(std::string("wandrec ") + wandrec::kVersion) + "},\n";
  o += "  \"extras\": {\"name\": " + json_string(in.name) +
       ", \"source\": " + json_string(in.source) +
       ", \"units\": \"glTF metres and seconds; recorded in mm\", \"origin_mm\": [" +
       detail::join3(in.origin) + "], \"relative\": " + (in.relative ? "true" : "false") + "},\n";
  o += "  \"scene\": 0,\n";
  o += "  \"scenes\": [{\"name\": " + json_string(in.name) + ", \"nodes\": [0]}],\n";
  o += "  \"nodes\": [\n";
  if (in.relative) {
    o += "    {\"name\": " + json_string(in.name + "_origin") + ", \"translation\": [" +
         detail::join3(origin_m) + "], \"children\": [1]},\n";
  }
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
