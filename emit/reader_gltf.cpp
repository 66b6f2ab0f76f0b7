// SPDX-License-Identifier: MIT
// read_gltf: a glTF 2.0 asset (.gltf text with data-URI buffers, or the GLB
// container) as the pose of its animated node: the first animation's
// translation and rotation channels on one node, under the fixed
// transforms of its parents (rigid only). Every count, index and byte range
// is checked against what the file holds before it is read.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>

#include "emit/reader_detail.hpp"

namespace wandrec::emit::detail {

namespace {

static_assert(std::endian::native == std::endian::little, "glTF buffers are little-endian");

constexpr int kFloat = 5126;
constexpr std::size_t kMaxBytes = std::size_t{1} << 40;  // any offset or length in the JSON

std::uint32_t u32_at(std::string_view b, std::size_t off) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[off + i]);
  return v;
}

[[noreturn]] void glb_fail(const std::string& file, std::size_t off, const std::string& msg) {
  throw InputError(file, "byte " + std::to_string(off) + ": " + msg);
}

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

// Decodes base64 text (padding optional); nullopt on a bad character.
std::optional<std::string> base64_decode(std::string_view s) {
  while (!s.empty() && s.back() == '=') s.remove_suffix(1);
  std::string out;
  out.reserve(s.size() / 4 * 3 + 3);
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    const int v = base64_value(c);
    if (v < 0) return std::nullopt;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((acc >> bits) & 0xff);
    }
  }
  return out;
}

class GltfReader {
 public:
  GltfReader(const JsonDoc& doc, std::optional<std::string_view> bin) : d_(doc), bin_(bin) {}

  Motion run();

 private:
  const std::string& buffer(std::size_t i, const JsonPath& from);
  // `count` elements of `comps` floats of accessor i, checked finite.
  std::vector<float> floats(std::size_t i, const JsonPath& from, const char* type, int comps,
                            std::size_t& count);
  SampledTrack track(const Json& anim, std::size_t sampler, bool rotation, const JsonPath& at);
  const Json& array_item(const char* name, std::size_t i, const JsonPath& from);
  void node_transform(std::size_t node, Eigen::Vector3d& t, Eigen::Quaterniond& q, bool animated);

  const JsonDoc& d_;
  std::optional<std::string_view> bin_;
  std::vector<std::optional<std::string>> buffers_;
};

const Json& GltfReader::array_item(const char* name, std::size_t i, const JsonPath& from) {
  const Json* arr = d_.optional(d_.root(), name);
  if (!arr || !arr->is_array())
    d_.fail(from, std::string("refers to ") + name + " but there are none");
  if (i >= arr->size())
    d_.fail(from, std::string(name) + "[" + std::to_string(i) + "] does not exist (there are " +
                      std::to_string(arr->size()) + ")");
  return (*arr)[i];
}

const std::string& GltfReader::buffer(std::size_t i, const JsonPath& from) {
  const JsonPath at = JsonPath{"buffers"} / i;
  const Json& b = array_item("buffers", i, from);
  if (buffers_.size() <= i) buffers_.resize(i + 1);
  if (buffers_[i]) return *buffers_[i];
  const std::size_t length = d_.index(d_.member(b, at, "byteLength"), at / "byteLength", kMaxBytes);
  std::string data;
  if (const Json* uri = d_.optional(b, "uri")) {
    const std::string& u = d_.string(*uri, at / "uri");
    const std::size_t comma = u.find(',');
    if (u.rfind("data:", 0) != 0 || comma == std::string::npos ||
        u.substr(0, comma).find(";base64") == std::string::npos) {
      d_.fail(at / "uri", "only base64 data URIs are read, not '" + u.substr(0, 64) + "'");
    }
    auto decoded = base64_decode(std::string_view(u).substr(comma + 1));
    if (!decoded) d_.fail(at / "uri", "invalid base64 in the data URI");
    data = std::move(*decoded);
  } else {
    if (!bin_ || i != 0) d_.fail(at, "buffer has no uri and there is no GLB BIN chunk for it");
    data = std::string(*bin_);
  }
  if (data.size() < length)
    d_.fail(at / "byteLength", "buffer holds " + std::to_string(data.size()) +
                                   " bytes, fewer than byteLength " + std::to_string(length));
  data.resize(length);
  buffers_[i] = std::move(data);
  return *buffers_[i];
}

std::vector<float> GltfReader::floats(std::size_t i, const JsonPath& from, const char* type,
                                      int comps, std::size_t& count) {
  const JsonPath at = JsonPath{"accessors"} / i;
  const Json& a = array_item("accessors", i, from);
  if (d_.optional(a, "sparse")) d_.fail(at / "sparse", "sparse accessors are not read");
  if (d_.index(d_.member(a, at, "componentType"), at / "componentType", 1u << 20) != kFloat)
    d_.fail(at / "componentType", "expected 5126 (FLOAT)");
  const std::string& t = d_.string(d_.member(a, at, "type"), at / "type");
  if (t != type) d_.fail(at / "type", std::string("expected ") + type + ", got " + t);
  count = d_.index(d_.member(a, at, "count"), at / "count", 3 * kMaxMotionSamples);
  if (count == 0) d_.fail(at / "count", "accessor is empty");
  const std::size_t vi = d_.index(d_.member(a, at, "bufferView"), at / "bufferView", kMaxBytes);
  const std::size_t a_off =
      d_.optional(a, "byteOffset") ? d_.index(a["byteOffset"], at / "byteOffset", kMaxBytes) : 0;
  const JsonPath vat = JsonPath{"bufferViews"} / vi;
  const Json& v = array_item("bufferViews", vi, at / "bufferView");
  const std::size_t bi = d_.index(d_.member(v, vat, "buffer"), vat / "buffer", kMaxBytes);
  const std::size_t v_len =
      d_.index(d_.member(v, vat, "byteLength"), vat / "byteLength", kMaxBytes);
  const std::size_t v_off =
      d_.optional(v, "byteOffset") ? d_.index(v["byteOffset"], vat / "byteOffset", kMaxBytes) : 0;
  const std::size_t elem = 4 * static_cast<std::size_t>(comps);
  std::size_t stride = elem;
  if (const Json* s = d_.optional(v, "byteStride")) {
    stride = d_.index(*s, vat / "byteStride", 252);
    if (stride < elem || stride % 4)
      d_.fail(vat / "byteStride", "byteStride does not fit the accessor");
  }
  const std::string& data = buffer(bi, vat / "buffer");
  if (v_off + v_len > data.size())
    d_.fail(vat, "buffer view runs past the end of buffer " + std::to_string(bi) + " (" +
                     std::to_string(v_off + v_len) + " > " + std::to_string(data.size()) +
                     " bytes)");
  if (a_off % 4) d_.fail(at / "byteOffset", "byteOffset is not a multiple of 4");
  if (a_off + (count - 1) * stride + elem > v_len)
    d_.fail(at, "accessor runs past the end of its buffer view (" +
                    std::to_string(a_off + (count - 1) * stride + elem) + " > " +
                    std::to_string(v_len) + " bytes)");
  std::vector<float> out(count * static_cast<std::size_t>(comps));
  for (std::size_t k = 0; k < count; ++k) {
    const char* p = data.data() + v_off + a_off + k * stride;
    std::memcpy(&out[k * static_cast<std::size_t>(comps)], p, elem);
    for (int c = 0; c < comps; ++c) {
      const float x = out[k * static_cast<std::size_t>(comps) + static_cast<std::size_t>(c)];
      if (!std::isfinite(x)) d_.fail(at, "element " + std::to_string(k) + " is not finite");
      if (std::abs(x) > kMaxMotionValue)
        d_.fail(at, "element " + std::to_string(k) + " is beyond +-1e12");
    }
  }
  return out;
}

SampledTrack GltfReader::track(const Json& anim, std::size_t sampler, bool rotation,
                               const JsonPath& anim_at) {
  const Json& samplers = d_.member(anim, anim_at, "samplers");
  const JsonPath at = anim_at / "samplers" / sampler;
  if (!samplers.is_array() || sampler >= samplers.size())
    d_.fail(anim_at / "samplers", "sampler " + std::to_string(sampler) + " does not exist");
  const Json& s = samplers[sampler];
  SampledTrack tr;
  if (const Json* interp = d_.optional(s, "interpolation")) {
    const std::string& i = d_.string(*interp, at / "interpolation");
    if (i == "LINEAR") {
      tr.interpolation = SampledTrack::Interpolation::Linear;
    } else if (i == "STEP") {
      tr.interpolation = SampledTrack::Interpolation::Step;
    } else if (i == "CUBICSPLINE") {
      tr.interpolation = SampledTrack::Interpolation::CubicSpline;
    } else {
      d_.fail(at / "interpolation", "unknown interpolation '" + i + "'");
    }
  }
  const std::size_t in = d_.index(d_.member(s, at, "input"), at / "input", kMaxBytes);
  const std::size_t outi = d_.index(d_.member(s, at, "output"), at / "output", kMaxBytes);
  std::size_t n = 0, m = 0;
  const std::vector<float> times = floats(in, at / "input", "SCALAR", 1, n);
  if (n > kMaxMotionSamples)
    d_.fail(at / "input", "more than " + std::to_string(kMaxMotionSamples) + " times");
  for (std::size_t k = 0; k < n; ++k) {
    tr.times.push_back(times[k]);
    if (k > 0 && !(times[k] > times[k - 1]))
      d_.fail(JsonPath{"accessors"} / in,
              "time " + std::to_string(k) + " is not after the previous one");
  }
  const int comps = rotation ? 4 : 3;
  const std::vector<float> values =
      floats(outi, at / "output", rotation ? "VEC4" : "VEC3", comps, m);
  const bool cubic = tr.interpolation == SampledTrack::Interpolation::CubicSpline;
  if (m != (cubic ? 3 * n : n))
    d_.fail(JsonPath{"accessors"} / outi,
            "output has " + std::to_string(m) + " elements, expected " +
                std::to_string(cubic ? 3 * n : n) + " for " + std::to_string(n) + " times");
  for (std::size_t k = 0; k < m; ++k) {
    const float* v = &values[k * static_cast<std::size_t>(comps)];
    if (rotation) {
      const Eigen::Quaterniond q(v[3], v[0], v[1], v[2]);
      const bool is_value = !cubic || k % 3 == 1;
      if (is_value && std::abs(q.norm() - 1.0) > 1e-5)
        d_.fail(JsonPath{"accessors"} / outi,
                "rotation " + std::to_string(k) + " is not a unit quaternion");
      tr.quats.push_back(q);
    } else {
      tr.vectors.emplace_back(v[0], v[1], v[2]);
    }
  }
  return tr;
}

void GltfReader::node_transform(std::size_t node, Eigen::Vector3d& t, Eigen::Quaterniond& q,
                                bool animated) {
  const JsonPath at = JsonPath{"nodes"} / node;
  const Json& n = array_item("nodes", node, at);
  t.setZero();
  q.setIdentity();
  if (const Json* mat = d_.optional(n, "matrix")) {
    if (animated) d_.fail(at / "matrix", "an animated node must not have a matrix");
    if (!mat->is_array() || mat->size() != 16) d_.fail(at / "matrix", "expected 16 numbers");
    Eigen::Matrix4d M;
    for (int k = 0; k < 16; ++k)
      M(k % 4, k / 4) = d_.number((*mat)[static_cast<std::size_t>(k)],
                                  at / "matrix" / static_cast<std::size_t>(k));
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0 ||
        M.row(3) != Eigen::RowVector4d(0, 0, 0, 1))
      d_.fail(at / "matrix", "the matrix of a parent node must be a rotation and a translation");
    t = M.topRightCorner<3, 1>();
    q = Eigen::Quaterniond(R);
    return;
  }
  if (const Json* tr = d_.optional(n, "translation")) t = d_.vec3(*tr, at / "translation");
  if (const Json* r = d_.optional(n, "rotation")) {
    if (!r->is_array() || r->size() != 4) d_.fail(at / "rotation", "expected [x, y, z, w]");
    q = Eigen::Quaterniond(
        d_.number((*r)[3], at / "rotation" / 3), d_.number((*r)[0], at / "rotation" / 0),
        d_.number((*r)[1], at / "rotation" / 1), d_.number((*r)[2], at / "rotation" / 2));
    if (std::abs(q.norm() - 1.0) > 1e-5) d_.fail(at / "rotation", "not a unit quaternion");
    q.normalize();
  }
  if (!animated) {
    if (const Json* s = d_.optional(n, "scale")) {
      const Eigen::Vector3d sc = d_.vec3(*s, at / "scale");
      if ((sc - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff() > 1e-6)
        d_.fail(at / "scale", "a parent node with a scale is not read (rigid transforms only)");
    }
  }
}

Motion GltfReader::run() {
  const Json& r = d_.root();
  const Json& asset = d_.member(r, {}, "asset");
  const std::string& version =
      d_.string(d_.member(asset, {"asset"}, "version"), {"asset", "version"});
  if (version.rfind("2.", 0) != 0) d_.fail({"asset", "version"}, "not glTF 2.x");
  const Json* anims = d_.optional(r, "animations");
  if (!anims || !anims->is_array() || anims->empty()) d_.fail({}, "the asset has no animation");
  const JsonPath aat = JsonPath{"animations"} / std::size_t{0};
  const Json& anim = (*anims)[0];
  const Json& channels = d_.member(anim, aat, "channels");
  if (!channels.is_array()) d_.fail(aat / "channels", "expected an array");
  std::optional<std::size_t> node, t_sampler, r_sampler;
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const JsonPath cat = aat / "channels" / i;
    const Json& c = channels[i];
    const Json& target = d_.member(c, cat, "target");
    const std::string& path =
        d_.string(d_.member(target, cat / "target", "path"), cat / "target" / "path");
    if (path != "translation" && path != "rotation") continue;
    const Json* nj = d_.optional(target, "node");
    if (!nj) continue;
    const std::size_t n = d_.index(*nj, cat / "target" / "node", kMaxBytes);
    if (node && *node != n) continue;  // channels of another node
    node = n;
    const std::size_t s = d_.index(d_.member(c, cat, "sampler"), cat / "sampler", kMaxBytes);
    auto& slot = path == "translation" ? t_sampler : r_sampler;
    if (slot) d_.fail(cat, "a second " + path + " channel for node " + std::to_string(n));
    slot = s;
  }
  if (!node) d_.fail(aat / "channels", "no translation or rotation channel on a node");

  Motion m;
  m.file = d_.file();
  m.yup = true;
  node_transform(*node, m.fixed_translation, m.fixed_rotation, true);
  if (t_sampler) m.translation = track(anim, *t_sampler, false, aat);
  if (r_sampler) m.rotation = track(anim, *r_sampler, true, aat);

  // The parents: each node has at most one; the chain ends within the node count.
  const Json* nodes = d_.optional(r, "nodes");
  std::vector<std::optional<std::size_t>> parent(nodes->size());
  for (std::size_t i = 0; i < nodes->size(); ++i) {
    const Json* ch = d_.optional((*nodes)[i], "children");
    if (!ch) continue;
    const JsonPath at = JsonPath{"nodes"} / i / "children";
    if (!ch->is_array()) d_.fail(at, "expected an array");
    for (std::size_t k = 0; k < ch->size(); ++k) {
      const std::size_t c = d_.index((*ch)[k], at / k, nodes->size() - 1);
      if (parent[c] || c == i)
        d_.fail(at / k, "node " + std::to_string(c) + " has two parents or is its own");
      parent[c] = i;
    }
  }
  std::size_t steps = 0;
  for (auto p = parent[*node]; p; p = parent[*p]) {
    if (++steps > nodes->size()) d_.fail({"nodes"}, "the node hierarchy has a cycle");
    Eigen::Vector3d t;
    Eigen::Quaterniond q;
    node_transform(*p, t, q, false);
    m.parent_translation = q * m.parent_translation + t;
    m.parent_rotation = q * m.parent_rotation;
  }

  const Json& nj = (*nodes)[*node];
  const Json* extras = d_.optional(nj, "extras");
  const JsonPath eat = JsonPath{"nodes"} / *node / "extras";
  auto extra_string = [&](const char* key) -> std::string {
    const Json* v = extras ? d_.optional(*extras, key) : nullptr;
    return v ? d_.string(*v, eat / key) : std::string();
  };
  if (const Json* n = d_.optional(nj, "name"))
    m.name = d_.string(*n, JsonPath{"nodes"} / *node / "name");
  if (m.name.empty()) m.name = extra_string("name");
  const std::string frame = extra_string("input_frame");
  if (!frame.empty()) {
    try {
      m.frame = parse_frame(frame);
    } catch (const std::invalid_argument& e) {
      d_.fail(eat / "input_frame", e.what());
    }
  }
  if (const Json* off = extras ? d_.optional(*extras, "first_keyframe_s") : nullptr)
    m.time_offset = d_.number(*off, eat / "first_keyframe_s");
  m.axes = extra_string("axes");
  if (m.axes.empty()) m.axes = "+Y up, right-handed (glTF)";
  m.units = extra_string("units");
  if (m.units.empty()) m.units = "metres, seconds (glTF)";

  static const char* const kInterp[3] = {"LINEAR", "STEP", "CUBICSPLINE"};
  auto describe = [&](const std::optional<SampledTrack>& t) {
    return t ? std::string(kInterp[static_cast<int>(t->interpolation)]) : std::string("fixed");
  };
  m.interpolation = "translation " + describe(m.translation) + ", rotation " + describe(m.rotation);
  const SampledTrack& main = m.translation ? *m.translation : *m.rotation;
  m.sampled = main.interpolation != SampledTrack::Interpolation::CubicSpline;
  m.count = main.times.size();
  double lo = main.times.front(), hi = main.times.back();
  for (const auto* t : {&m.translation, &m.rotation}) {
    if (*t) {
      lo = std::min(lo, (*t)->times.front());
      hi = std::max(hi, (*t)->times.back());
    }
  }
  m.t_first = lo + m.time_offset;
  m.t_last = hi + m.time_offset;
  return m;
}

}  // namespace

Motion read_gltf(std::string_view bytes, const std::string& file, bool binary) {
  if (!binary) {
    const JsonDoc doc(bytes, file, true);
    Motion m = GltfReader(doc, std::nullopt).run();
    m.format = MotionFormat::Gltf;
    return m;
  }
  if (bytes.size() < 12) glb_fail(file, bytes.size(), "shorter than the 12-byte GLB header");
  if (u32_at(bytes, 0) != 0x46546C67) glb_fail(file, 0, "not a GLB file (magic is not \"glTF\")");
  if (u32_at(bytes, 4) != 2)
    glb_fail(file, 4, "GLB version " + std::to_string(u32_at(bytes, 4)) + " (this reader knows 2)");
  const std::size_t length = u32_at(bytes, 8);
  if (length != bytes.size())
    glb_fail(file, 8,
             "header gives a length of " + std::to_string(length) + " bytes, the file has " +
                 std::to_string(bytes.size()));
  if (bytes.size() < 20) glb_fail(file, 12, "the file ends before the JSON chunk header");
  const std::size_t json_len = u32_at(bytes, 12);
  if (u32_at(bytes, 16) != 0x4E4F534A) glb_fail(file, 16, "the first chunk is not JSON");
  if (json_len > bytes.size() - 20)
    glb_fail(file, 12,
             "JSON chunk of " + std::to_string(json_len) +
                 " bytes runs past the end of the file (" + std::to_string(bytes.size() - 20) +
                 " bytes left)");
  std::optional<std::string_view> bin;
  const std::size_t next = 20 + json_len;
  if (bytes.size() - next >= 8) {
    const std::size_t bin_len = u32_at(bytes, next);
    if (u32_at(bytes, next + 4) == 0x004E4942) {
      if (bin_len > bytes.size() - next - 8)
        glb_fail(file, next,
                 "BIN chunk of " + std::to_string(bin_len) +
                     " bytes runs past the end of the file (" +
                     std::to_string(bytes.size() - next - 8) + " bytes left)");
      bin = bytes.substr(next + 8, bin_len);
    }
  } else if (bytes.size() != next) {
    glb_fail(file, next, "the file ends inside a chunk header");
  }
  const JsonDoc doc(bytes.substr(20, json_len), file, false, 20);
  Motion m = GltfReader(doc, bin).run();
  m.format = MotionFormat::Glb;
  return m;
}

}  // namespace wandrec::emit::detail
