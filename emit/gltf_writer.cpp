// SPDX-License-Identifier: MIT
// render_gltf / render_glb: a glTF 2.0 asset (.gltf with the buffer as a
// base64 data URI, or the binary GLB container) with one animated node:
// either translation on a CUBICSPLINE sampler (glTF's Hermite form:
// in-tangent, value, out-tangent per keyframe, tangents are velocities, the
// same curve as our Bezier) and rotation on a LINEAR sampler (slerp), or
// both baked as LINEAR samplers at a fixed rate. glTF stores metres, +Y up,
// float32 and times from 0; the animated node sits under a frame node
// placed at the origin, so the scene shows world positions (origin + p for
// relative paths, p for absolute ones). The node carries the wand cube as a
// mesh with one coloured face per tag.
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "emit/emit.hpp"
#include "pipeline/bezier.hpp"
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
  void add_u16(std::uint16_t v) {
    data_ += static_cast<char>(v & 0xff);
    data_ += static_cast<char>(v >> 8);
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

// A JSON number of a float32 value, written as the shortest text that reads
// back to the same float: the double nearest to std::to_chars(float)'s
// text, whose shortest double text is that same text.
double fnum(float f) {
  if (!std::isfinite(f)) throw std::domain_error("glTF: value is not finite");
  if (f == 0.0f) return 0.0;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, f);
  double d = 0.0;
  std::from_chars(buf, r.ptr, d);
  return d;
}

using Json = nlohmann::ordered_json;  // members in the order a reader expects them

Json vec3(const Eigen::Vector3d& v) {
  return Json::array({number(v.x()), number(v.y()), number(v.z())});
}

Json fvec(const float* v, int n) {
  Json a = Json::array();
  for (int i = 0; i < n; ++i) a.push_back(fnum(v[i]));
  return a;
}

// Segment k -> k+1 of our curve (pipeline/bezier.hpp) as the cubic
// polynomial it is, evaluated at method time tau without clamping: position
// and velocity (mm, mm/s).
void segment_cubic(const pipeline::Keyframe& key0, const pipeline::Keyframe& key1, double tau,
                   Eigen::Vector3d& p, Eigen::Vector3d& v) {
  const pipeline::Sample& k0 = key0.s;
  const pipeline::Sample& k1 = key1.s;
  const double T = k1.t - k0.t;
  const double u = (tau - k0.t) / T;
  const Eigen::Vector3d p1 = k0.p + k0.v * (T / 3.0);
  const Eigen::Vector3d p2 = k1.p - pipeline::incoming_velocity(key1) * (T / 3.0);
  const double a = 1.0 - u;
  p = a * a * a * k0.p + 3.0 * a * a * u * p1 + 3.0 * a * u * u * p2 + u * u * u * k1.p;
  v = (3.0 * a * a * (p1 - k0.p) + 6.0 * a * u * (p2 - p1) + 3.0 * u * u * (k1.p - p2)) / T;
}

// Unit quaternions with signs made consistent so that neighbours have a
// non-negative dot product: the same rotations, and any slerp then takes
// the shorter arc as pipeline::evaluate does.
void make_continuous(std::vector<Eigen::Quaterniond>& qs) {
  for (std::size_t i = 0; i < qs.size(); ++i) {
    qs[i].normalize();
    if (i > 0 && qs[i - 1].dot(qs[i]) < 0.0) qs[i].coeffs() = -qs[i].coeffs();
  }
}

// The animation data in glTF's frame: +Y up, metres, glTF times (float32,
// 0 at the first keyframe), positions relative to the origin node.
struct Track {
  bool cubic = false;  // translation: in, value, out per time; else one value
  bool step = false;   // a single pose
  std::vector<float> times;
  std::vector<Eigen::Vector3d> trans;  // metres (m/s for tangents)
  std::vector<Eigen::Quaterniond> rot;
};

struct Frames {
  Eigen::Matrix3d C;
  Eigen::Quaterniond c;
  Eigen::Vector3d offset;  // mm, input frame: subtracted from the positions
};

Frames frames_of(const EmitInput& in) {
  Frames f;
  f.C = yup_from_input(in.frame);
  f.c = Eigen::Quaterniond(f.C);
  f.offset = in.relative ? Eigen::Vector3d::Zero() : in.origin;
  return f;
}

// float32 cannot hold our keyframe times exactly, so every segment is
// re-expressed on the float32 times tau_k: value and tangents are our
// segment's cubic (extrapolated by at most half a float32 step) at tau_k,
// which makes the glTF Hermite equal our cubic on the shifted interval
// instead of a time-shifted copy of it.
Track cubic_track(const EmitInput& in, const Frames& f) {
  const auto& K = in.keyframes;
  const std::size_t n = K.size();
  const double t_first = K.front().s.t;
  Track tr;
  tr.cubic = n >= 2;  // CUBICSPLINE needs two keyframes; one is a STEP pose
  tr.step = n < 2;
  for (std::size_t k = 0; k < n; ++k) {
    const float tf = static_cast<float>(K[k].s.t - t_first);
    tr.times.push_back(tf);
    const double tau = t_first + static_cast<double>(tf);
    Eigen::Vector3d pl = K[k].s.p, vl = pipeline::incoming_velocity(K[k]), pr = K[k].s.p,
                    vr = K[k].s.v;
    if (k > 0) segment_cubic(K[k - 1], K[k], tau, pl, vl);
    if (k + 1 < n) segment_cubic(K[k], K[k + 1], tau, pr, vr);
    // At a velocity break the two segments part by (v - v_in)(tau - t_k):
    // the value between them halves that float32 time-rounding error.
    const Eigen::Vector3d value =
        (k + 1 < n ? (k > 0 && K[k].v_in ? Eigen::Vector3d(0.5 * (pl + pr)) : pr) : pl) - f.offset;
    if (tr.cubic) tr.trans.push_back(f.C * (k > 0 ? vl : vr) * kMetresPerMm);
    tr.trans.push_back(f.C * value * kMetresPerMm);
    if (tr.cubic) tr.trans.push_back(f.C * (k + 1 < n ? vr : vl) * kMetresPerMm);
    tr.rot.push_back(f.c * K[k].s.q);
  }
  make_continuous(tr.rot);
  return tr;
}

// The curve sampled at t_first + i / rate (on float32 glTF times) and at
// t_last, for LINEAR samplers.
Track baked_track(const EmitInput& in, const Frames& f) {
  const auto& K = in.keyframes;
  const double t_first = K.front().s.t, t_last = K.back().s.t;
  Track tr;
  tr.step = K.size() < 2;
  auto add = [&](double t) {
    const float tf = static_cast<float>(t - t_first);
    if (!tr.times.empty() && !(tf > tr.times.back())) return;
    const auto s = pipeline::evaluate(K, t_first + static_cast<double>(tf));
    tr.times.push_back(tf);
    tr.trans.push_back(f.C * (s.p - f.offset) * kMetresPerMm);
    tr.rot.push_back(f.c * s.q);
  };
  for (std::size_t i = 0;; ++i) {
    const double t = t_first + static_cast<double>(i) / in.gltf_sampling.rate_hz;
    if (!(t < t_last)) break;
    add(t);
  }
  if (tr.times.empty() || static_cast<float>(t_last - t_first) > tr.times.back()) {
    add(t_last);
  } else {
    tr.times.pop_back();  // the last grid time rounds onto t_last: t_last replaces it
    tr.trans.pop_back();
    tr.rot.pop_back();
    add(t_last);
  }
  make_continuous(tr.rot);
  return tr;
}

Track track_of(const EmitInput& in, const Frames& f) {
  return in.gltf_sampling.cubic() || in.keyframes.size() < 2 ? cubic_track(in, f)
                                                             : baked_track(in, f);
}

// The glTF JSON and its binary buffer, filled part by part.
class Builder {
 public:
  int view(std::size_t offset, int target) {
    Json v = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", blob.size() - offset}};
    if (target) v["target"] = target;
    views.push_back(v);
    return static_cast<int>(views.size()) - 1;
  }
  int accessor(int view, int component, std::size_t count, const char* type, Json extra = {}) {
    Json a = {{"bufferView", view}, {"componentType", component}, {"count", count}, {"type", type}};
    for (auto& [k, v] : extra.items()) a[k] = v;
    accessors.push_back(a);
    return static_cast<int>(accessors.size()) - 1;
  }
  Blob blob;
  Json views = Json::array(), accessors = Json::array();
};

constexpr int kFloat = 5126;           // componentType FLOAT
constexpr int kUnsignedShort = 5123;   // componentType UNSIGNED_SHORT
constexpr int kArrayBuffer = 34962;    // bufferView target of vertex data
constexpr int kElementBuffer = 34963;  // bufferView target of indices

// The wand cube: one primitive and material per face (4 vertices, 2
// triangles, counter-clockwise seen from outside), in the cube frame, so
// the node's rotation turns it as the wand turned.
Json cube_mesh(const EmitInput& in, Builder& b, Json& materials) {
  const double h = 0.5 * in.mesh.edge_mm * kMetresPerMm;
  Json primitives = Json::array();
  for (int face = 0; face < 6; ++face) {
    const int axis = face / 2;
    const double sign = face % 2 ? -1.0 : 1.0;
    const Eigen::Vector3d n = sign * Eigen::Vector3d::Unit(axis);
    Eigen::Vector3d u = Eigen::Vector3d::Unit((axis + 1) % 3);
    Eigen::Vector3d w = Eigen::Vector3d::Unit((axis + 2) % 3);
    if (sign < 0) std::swap(u, w);  // keeps u x w = n
    const Eigen::Vector3d corners[4] = {n - u - w, n + u - w, n + u + w, n - u + w};
    float lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    std::size_t start = b.blob.size();
    for (int k = 0; k < 4; ++k) {
      for (int c = 0; c < 3; ++c) {
        const float v = static_cast<float>(h * corners[k][c]);
        b.blob.add(v);
        lo[c] = k == 0 ? v : std::min(lo[c], v);
        hi[c] = k == 0 ? v : std::max(hi[c], v);
      }
    }
    const int pos = b.accessor(b.view(start, kArrayBuffer), kFloat, 4, "VEC3",
                               {{"min", fvec(lo, 3)}, {"max", fvec(hi, 3)}});
    start = b.blob.size();
    for (int k = 0; k < 4; ++k) {
      for (int c = 0; c < 3; ++c) b.blob.add(static_cast<float>(n[c]));
    }
    const int nrm = b.accessor(b.view(start, kArrayBuffer), kFloat, 4, "VEC3");
    start = b.blob.size();
    for (std::uint16_t i : {0, 1, 2, 0, 2, 3}) b.blob.add_u16(i);
    const int idx = b.accessor(b.view(start, kElementBuffer), kUnsignedShort, 6, "SCALAR");
    const int id = in.mesh.face_ids[static_cast<std::size_t>(face)];
    const Eigen::Vector3d rgb = tag_colour(id);
    const float colour[4] = {static_cast<float>(rgb.x()), static_cast<float>(rgb.y()),
                             static_cast<float>(rgb.z()), 1.0f};
    static const char* const kFace[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    materials.push_back(
        {{"name", in.name + (id >= 0 ? "-tag" + std::to_string(id) : std::string("-face")) + " " +
                      kFace[face]},
         {"pbrMetallicRoughness",
          {{"baseColorFactor", fvec(colour, 4)},
           {"metallicFactor", 0},
           {"roughnessFactor", 0.8}}}});
    primitives.push_back({{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}}},
                          {"indices", idx},
                          {"material", static_cast<int>(materials.size()) - 1}});
  }
  return {{"name", in.name + "-cube"}, {"primitives", primitives}};
}

// The asset without its buffer's location: the caller adds the data URI
// (.gltf) or leaves it out (GLB's BIN chunk).
Json build(const EmitInput& in, Blob& bin) {
  const auto& K = in.keyframes;
  const Frames fr = frames_of(in);
  const Track tr = track_of(in, fr);
  const std::size_t n = tr.times.size();
  Builder b;

  std::size_t start = 0;
  for (float t : tr.times) b.blob.add(t);
  const int times = b.accessor(b.view(start, 0), kFloat, n, "SCALAR",
                               {{"min", Json::array({fnum(tr.times.front())})},
                                {"max", Json::array({fnum(tr.times.back())})}});
  start = b.blob.size();
  for (const auto& v : tr.trans) {
    for (int c = 0; c < 3; ++c) b.blob.add(static_cast<float>(v[c]));
  }
  const int trans = b.accessor(b.view(start, 0), kFloat, tr.trans.size(), "VEC3");
  start = b.blob.size();
  for (const auto& q : tr.rot) {
    for (double c : {q.x(), q.y(), q.z(), q.w()}) b.blob.add(static_cast<float>(c));
  }
  const int rot = b.accessor(b.view(start, 0), kFloat, n, "VEC4");

  Json materials = Json::array();
  Json meshes = Json::array();
  if (in.gltf_mesh) meshes.push_back(cube_mesh(in, b, materials));

  const double t_first = K.front().s.t;
  const char* axes = in.frame == Frame::World
                         ? "+Y up, right-handed; from the world frame (+Z up): (X, Z, -Y)"
                         : "+Y up, right-handed; from the camera frame (x right, y down, z "
                           "forward): (x, -y, -z)";
  const Json extras = {{"name", in.name},
                       {"source", in.source},
                       {"axes", axes},
                       {"units", "metres, seconds; recorded in mm"},
                       {"input_frame", to_string(in.frame)},
                       {"origin_mm", vec3(in.origin)},
                       {"relative", in.relative},
                       {"time_offset_s", number(in.start_time_s + t_first)},
                       {"first_keyframe_s", number(t_first)},
                       {"sampling", to_string(in.gltf_sampling)}};
  const std::size_t value0 = tr.cubic ? 1 : 0;
  float p0[3], q0[4];
  for (int c = 0; c < 3; ++c) p0[c] = static_cast<float>(tr.trans[value0][c]);
  const auto& r0 = tr.rot.front();
  q0[0] = static_cast<float>(r0.x());
  q0[1] = static_cast<float>(r0.y());
  q0[2] = static_cast<float>(r0.z());
  q0[3] = static_cast<float>(r0.w());
  const int node = 1;
  Json animated = {{"name", in.name}, {"translation", fvec(p0, 3)}, {"rotation", fvec(q0, 4)}};
  if (in.gltf_mesh) animated["mesh"] = 0;
  animated["extras"] = extras;
  const Json nodes = Json::array({{{"name", in.name + "-origin"},
                                   {"translation", vec3(fr.C * in.origin * kMetresPerMm)},
                                   {"children", Json::array({node})}},
                                  animated});
  const char* interp_t = tr.step ? "STEP" : tr.cubic ? "CUBICSPLINE" : "LINEAR";
  const char* interp_r = tr.step ? "STEP" : "LINEAR";
  const Json samplers =
      Json::array({{{"input", times}, {"output", trans}, {"interpolation", interp_t}},
                   {{"input", times}, {"output", rot}, {"interpolation", interp_r}}});
  const Json channels =
      Json::array({{{"sampler", 0}, {"target", {{"node", node}, {"path", "translation"}}}},
                   {{"sampler", 1}, {"target", {{"node", node}, {"path", "rotation"}}}}});
  Json doc = {
      {"asset", {{"version", "2.0"}, {"generator", std::string("wandrec ") + wandrec::kVersion}}},
      {"scene", 0},
      {"scenes",
       Json::array(
           {{{"name", in.name + "-scene"}, {"nodes", Json::array({0})}, {"extras", extras}}})},
      {"nodes", nodes}};
  if (in.gltf_mesh) {
    doc["meshes"] = meshes;
    doc["materials"] = materials;
  }
  doc["animations"] =
      Json::array({{{"name", in.name}, {"samplers", samplers}, {"channels", channels}}});
  doc["accessors"] = b.accessors;
  doc["bufferViews"] = b.views;
  doc["buffers"] = Json::array({{{"byteLength", b.blob.size()}}});
  bin = std::move(b.blob);
  return doc;
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xff);
}

}  // namespace

std::string render_gltf(const EmitInput& in) {
  Blob bin;
  Json doc = build(in, bin);
  doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin.data());
  return doc.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

// GLB (glTF 2.0 section "Binary glTF Layout"): 12-byte header (magic
// "glTF", version 2, total length), a JSON chunk padded with spaces and a
// BIN chunk padded with zeros, each chunk's length a multiple of 4.
std::string render_glb(const EmitInput& in) {
  Blob bin;
  const Json doc = build(in, bin);
  std::string json = doc.dump(-1, ' ', false, Json::error_handler_t::replace);
  while (json.size() % 4) json += ' ';
  std::string data = bin.data();
  while (data.size() % 4) data += '\0';
  std::string out;
  put_u32(out, 0x46546C67);  // "glTF"
  put_u32(out, 2);
  put_u32(out, static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + data.size()));
  put_u32(out, static_cast<std::uint32_t>(json.size()));
  put_u32(out, 0x4E4F534A);  // "JSON"
  out += json;
  put_u32(out, static_cast<std::uint32_t>(data.size()));
  put_u32(out, 0x004E4942);  // "BIN\0"
  out += data;
  return out;
}

BakeError gltf_bake_error(const EmitInput& in) {
  BakeError e;
  e.rate_hz = in.gltf_sampling.rate_hz;
  if (in.gltf_sampling.cubic() || in.keyframes.size() < 2) return e;
  const Frames fr = frames_of(in);
  const Track tr = baked_track(in, fr);
  e.samples = tr.times.size();
  const double t_first = in.keyframes.front().s.t;
  auto widen3 = [](const Eigen::Vector3d& v) {
    return Eigen::Vector3d(static_cast<float>(v.x()), static_cast<float>(v.y()),
                           static_cast<float>(v.z()));
  };
  auto widenq = [](const Eigen::Quaterniond& q) {
    return Eigen::Quaterniond(static_cast<float>(q.w()), static_cast<float>(q.x()),
                              static_cast<float>(q.y()), static_cast<float>(q.z()))
        .normalized();
  };
  double sum2 = 0.0;
  std::size_t count = 0;
  constexpr int kSteps = 16;
  std::size_t next_key = 0;  // velocity breaks are sampled at their own time too
  for (std::size_t i = 0; i + 1 < tr.times.size(); ++i) {
    const double t0 = tr.times[i], t1 = tr.times[i + 1];
    const Eigen::Vector3d p0 = widen3(tr.trans[i]), p1 = widen3(tr.trans[i + 1]);
    const Eigen::Quaterniond q0 = widenq(tr.rot[i]), q1 = widenq(tr.rot[i + 1]);
    std::vector<double> us;
    for (int j = 0; j < kSteps; ++j) us.push_back(static_cast<double>(j) / kSteps);
    for (; next_key < in.keyframes.size(); ++next_key) {
      const double tk = in.keyframes[next_key].s.t - t_first;
      if (tk >= t1) break;
      if (tk > t0 && in.keyframes[next_key].v_in) us.push_back((tk - t0) / (t1 - t0));
    }
    for (const double u : us) {
      const auto s = pipeline::evaluate(in.keyframes, t_first + t0 + u * (t1 - t0));
      const Eigen::Vector3d want = fr.C * (s.p - fr.offset) * kMetresPerMm;
      const double d = ((p0 + u * (p1 - p0)) - want).norm() / kMetresPerMm;
      e.position_max_mm = std::max(e.position_max_mm, d);
      sum2 += d * d;
      ++count;
      const double a = q0.slerp(u, q1).angularDistance(fr.c * s.q);
      e.rotation_max_deg = std::max(e.rotation_max_deg, a * 180.0 / 3.141592653589793);
    }
  }
  e.position_rms_mm = count ? std::sqrt(sum2 / static_cast<double>(count)) : 0.0;
  return e;
}

}  // namespace wandrec::emit
