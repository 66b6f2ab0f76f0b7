// SPDX-License-Identifier: MIT
// JsonDoc (JSON with the place of each value in its messages) and the
// reader of NAME.json (docs/wandrec-motion.schema.json).
#include <cmath>
#include <cstring>

#include "common/number_format.hpp"
#include "emit/reader_detail.hpp"
#include "pipeline/bezier.hpp"

namespace wandrec::emit::detail {

namespace {

constexpr std::size_t kMaxDepth = 64;

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

std::size_t skip_ws(std::string_view s, std::size_t i) {
  while (i < s.size() && is_space(s[i])) ++i;
  return i;
}

// Past the string starting at s[i] == '"'.
std::size_t skip_string(std::string_view s, std::size_t i) {
  ++i;
  while (i < s.size() && s[i] != '"') i += s[i] == '\\' ? 2 : 1;
  return std::min(i + 1, s.size());
}

// Past the value starting at s[i] (of a text nlohmann accepted).
std::size_t skip_value(std::string_view s, std::size_t i) {
  if (i >= s.size()) return i;
  if (s[i] == '"') return skip_string(s, i);
  if (s[i] == '{' || s[i] == '[') {
    std::size_t depth = 0;
    while (i < s.size()) {
      const char c = s[i];
      if (c == '"') {
        i = skip_string(s, i);
        continue;
      }
      if (c == '{' || c == '[') ++depth;
      if ((c == '}' || c == ']') && --depth == 0) return i + 1;
      ++i;
    }
    return i;
  }
  while (i < s.size() && !is_space(s[i]) && s[i] != ',' && s[i] != ']' && s[i] != '}') ++i;
  return i;
}

// Offset of the value at `path`, or of the deepest part of it that exists.
std::size_t locate(std::string_view s, const JsonPath& path) {
  std::size_t i = skip_ws(s, 0);
  for (const auto& step : path) {
    if (i >= s.size()) return i;
    const std::size_t here = i;
    if (const auto* key = std::get_if<std::string>(&step)) {
      if (s[i] != '{') return here;
      i = skip_ws(s, i + 1);
      bool found = false;
      while (i < s.size() && s[i] == '"') {
        const std::size_t end = skip_string(s, i);
        const std::string_view name = s.substr(i + 1, end - i - 2);
        i = skip_ws(s, end);
        if (i < s.size() && s[i] == ':') i = skip_ws(s, i + 1);
        if (name == *key) {
          found = true;
          break;
        }
        i = skip_ws(s, skip_value(s, i));
        if (i < s.size() && s[i] == ',') i = skip_ws(s, i + 1);
      }
      if (!found) return here;
    } else {
      if (s[i] != '[') return here;
      i = skip_ws(s, i + 1);
      for (std::size_t k = 0; k < std::get<std::size_t>(step); ++k) {
        if (i >= s.size() || s[i] == ']') return here;
        i = skip_ws(s, skip_value(s, i));
        if (i < s.size() && s[i] == ',') i = skip_ws(s, i + 1);
      }
      if (i >= s.size() || s[i] == ']') return here;
    }
  }
  return i;
}

// Offset of the first bracket nested deeper than kMaxDepth, or npos.
std::size_t too_deep(std::string_view s) {
  std::size_t depth = 0;
  for (std::size_t i = 0; i < s.size();) {
    const char c = s[i];
    if (c == '"') {
      i = skip_string(s, i);
      continue;
    }
    if (c == '{' || c == '[') {
      if (++depth > kMaxDepth) return i;
    } else if ((c == '}' || c == ']') && depth > 0) {
      --depth;
    }
    ++i;
  }
  return std::string_view::npos;
}

}  // namespace

std::pair<std::size_t, std::size_t> line_col(std::string_view text, std::size_t off) {
  off = std::min(off, text.size());
  std::size_t line = 1, start = 0;
  for (std::size_t i = 0; i < off; ++i) {
    if (text[i] == '\n') {
      ++line;
      start = i + 1;
    }
  }
  return {line, off - start + 1};
}

std::string path_text(const JsonPath& at) {
  if (at.empty()) return "the document";
  std::string o;
  for (const auto& step : at) {
    if (const auto* key = std::get_if<std::string>(&step)) {
      o += (o.empty() ? "" : ".") + *key;
    } else {
      o += "[" + std::to_string(std::get<std::size_t>(step)) + "]";
    }
  }
  return o;
}

JsonPath operator/(JsonPath p, std::string key) {
  p.emplace_back(std::move(key));
  return p;
}

JsonPath operator/(JsonPath p, std::size_t index) {
  p.emplace_back(index);
  return p;
}

JsonDoc::JsonDoc(std::string_view text, std::string file, bool lines, std::size_t base)
    : text_(text), file_(std::move(file)), lines_(lines), base_(base) {
  if (const std::size_t deep = too_deep(text); deep != std::string_view::npos) {
    fail_at_offset(deep, "JSON nested deeper than " + std::to_string(kMaxDepth) + " levels");
  }
  try {
    root_ = Json::parse(text.begin(), text.end());
  } catch (const Json::parse_error& e) {
    // e.byte counts from 1 and points at the last character read.
    std::string what = e.what();
    const std::size_t col = what.find("column ");
    const std::size_t colon = col == std::string::npos ? col : what.find(": ", col);
    if (colon != std::string::npos) what = what.substr(colon + 2);
    fail_at_offset(e.byte > 0 ? e.byte - 1 : 0, "invalid JSON: " + what);
  } catch (const Json::out_of_range& e) {
    // A number too large for a double: "... number overflow parsing 'TOKEN'",
    // placed at the token's first occurrence.
    const std::string what = e.what();
    const std::size_t open = what.find('\'');
    const std::size_t close = open == std::string::npos ? open : what.find('\'', open + 1);
    std::size_t at = 0;
    if (close != std::string::npos) {
      at = text.find(std::string_view(what).substr(open + 1, close - open - 1));
      if (at == std::string_view::npos) at = 0;
    }
    fail_at_offset(at, "invalid JSON: number out of range");
  }
  if (!root_.is_object()) fail({}, "the document is not a JSON object");
}

void JsonDoc::fail_at_offset(std::size_t offset, const std::string& message) const {
  if (lines_) {
    const auto [line, col] = line_col(text_, offset);
    throw InputError(file_, line, col, message);
  }
  throw InputError(file_, "byte " + std::to_string(base_ + offset) + ": " + message);
}

void JsonDoc::fail(const JsonPath& at, const std::string& message) const {
  fail_at_offset(locate(text_, at), at.empty() ? message : path_text(at) + ": " + message);
}

const Json* JsonDoc::optional(const Json& obj, const char* key) const {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  return it == obj.end() ? nullptr : &*it;
}

const Json& JsonDoc::member(const Json& obj, const JsonPath& at, const char* key) const {
  if (!obj.is_object()) fail(at, "expected an object");
  const auto it = obj.find(key);
  if (it == obj.end()) fail(at, std::string("missing '") + key + "'");
  return *it;
}

double JsonDoc::number(const Json& v, const JsonPath& at) const {
  if (!v.is_number()) fail(at, "expected a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(at, "number is not finite");
  if (std::abs(d) > kMaxMotionValue) fail(at, "number is beyond +-1e12");
  return d;
}

std::size_t JsonDoc::index(const Json& v, const JsonPath& at, std::size_t max) const {
  if (!v.is_number_unsigned()) {
    if (v.is_number_integer() || (v.is_number_float() && v.get<double>() < 0)) {
      fail(at, "expected a non-negative integer");
    }
    fail(at, "expected an integer");
  }
  const auto n = v.get<std::uint64_t>();
  if (n > max) fail(at, "integer " + std::to_string(n) + " is over " + std::to_string(max));
  return static_cast<std::size_t>(n);
}

const std::string& JsonDoc::string(const Json& v, const JsonPath& at) const {
  if (!v.is_string()) fail(at, "expected a string");
  return v.get_ref<const std::string&>();
}

Eigen::Vector3d JsonDoc::vec3(const Json& v, const JsonPath& at) const {
  if (!v.is_array() || v.size() != 3) fail(at, "expected an array of 3 numbers");
  return {number(v[0], at / 0), number(v[1], at / 1), number(v[2], at / 2)};
}

namespace {

Eigen::Quaterniond unit_wxyz(const JsonDoc& d, const Json& v, const JsonPath& at) {
  if (!v.is_array() || v.size() != 4) d.fail(at, "expected [w, x, y, z]");
  Eigen::Quaterniond q(d.number(v[0], at / 0), d.number(v[1], at / 1), d.number(v[2], at / 2),
                       d.number(v[3], at / 3));
  if (std::abs(q.norm() - 1.0) > 1e-6)
    d.fail(at, "orientation is not a unit quaternion (|q| must be 1 within 1e-6)");
  return q;
}

void expect_const(const JsonDoc& d, const Json& obj, const JsonPath& at, const char* key,
                  const char* want) {
  const Json& v = d.member(obj, at, key);
  if (d.string(v, at / key) != want)
    d.fail(at / key,
           std::string("expected \"") + want + "\", got \"" + v.get<std::string>() + "\"");
}

}  // namespace

Motion read_json_motion(std::string_view text, const std::string& file) {
  const JsonDoc d(text, file, true);
  const Json& r = d.root();
  const JsonPath top;
  if (d.string(d.member(r, top, "format"), {"format"}) != "wandrec-motion")
    d.fail({"format"}, "not a wandrec motion file (expected \"wandrec-motion\")");
  if (d.index(d.member(r, top, "version"), {"version"}, 1000) != 1)
    d.fail({"version"}, "unsupported version (this reader knows 1)");
  Motion m;
  m.file = file;
  m.format = MotionFormat::Json;
  m.name = d.string(d.member(r, top, "name"), {"name"});
  try {
    validate_name(m.name);
  } catch (const std::invalid_argument& e) {
    d.fail({"name"}, e.what());
  }
  const Json& units = d.member(r, top, "units");
  expect_const(d, units, {"units"}, "length", "mm");
  expect_const(d, units, {"units"}, "time", "s");
  // The recording frame and where its axes point, as the file states them.
  const Json& axes = d.member(r, top, "axes");
  const JsonPath at_axes{"axes"};
  const std::string& frame = d.string(d.member(axes, at_axes, "frame"), at_axes / "frame");
  try {
    m.frame = parse_frame(frame);
  } catch (const std::invalid_argument& e) {
    d.fail(at_axes / "frame", e.what());
  }
  const auto directions = axis_directions(*m.frame);
  expect_const(d, axes, at_axes, "x", directions[0]);
  expect_const(d, axes, at_axes, "y", directions[1]);
  expect_const(d, axes, at_axes, "z", directions[2]);
  expect_const(d, axes, at_axes, "handedness", "right");
  m.axes = frame + " frame, x " + directions[0] + ", y " + directions[1] + ", z " + directions[2] +
           ", right-handed";
  m.origin = d.vec3(d.member(r, top, "origin"), {"origin"});
  const Json& rel = d.member(r, top, "relative");
  if (!rel.is_boolean()) d.fail({"relative"}, "expected true or false");
  m.relative = rel.get<bool>();
  const Json& interp = d.member(r, top, "interpolation");
  expect_const(d, interp, {"interpolation"}, "position", "bezier3");
  expect_const(d, interp, {"interpolation"}, "orientation", "slerp");
  const Json& keys = d.member(r, top, "keyframes");
  if (!keys.is_array() || keys.empty()) d.fail({"keyframes"}, "expected a non-empty array");
  if (keys.size() > kMaxMotionSamples)
    d.fail({"keyframes"}, "more than " + std::to_string(kMaxMotionSamples) + " keyframes");
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const JsonPath at = JsonPath{"keyframes"} / i;
    const Json& k = keys[i];
    pipeline::Keyframe key;
    key.s.t = d.number(d.member(k, at, "t"), at / "t");
    key.s.p = d.vec3(d.member(k, at, "p"), at / "p");
    key.s.v = d.vec3(d.member(k, at, "v"), at / "v");
    if (const Json* vin = d.optional(k, "v_in")) key.v_in = d.vec3(*vin, at / "v_in");
    key.s.q = unit_wxyz(d, d.member(k, at, "q"), at / "q");
    key.index = d.index(d.member(k, at, "index"), at / "index", kMaxMotionSamples * 100);
    const std::string& reason = d.string(d.member(k, at, "reason"), at / "reason");
    bool known = false;
    for (pipeline::KeyframeReason kr : pipeline::kKeyframeReasons) {
      if (reason == pipeline::to_string(kr)) {
        key.reason = kr;
        known = true;
      }
    }
    if (!known) d.fail(at / "reason", "unknown keyframe reason '" + reason + "'");
    if (!m.keyframes.empty() && !(key.s.t > m.keyframes.back().s.t))
      d.fail(at / "t", "keyframe time is not after the previous one");
    m.keyframes.push_back(key);
  }
  // The curve samples must be the keyframes' curve: a file whose two parts
  // disagree is refused.
  const Json& curve = d.member(r, top, "curve");
  const Json& samples = d.member(curve, {"curve"}, "samples");
  if (!samples.is_array()) d.fail({"curve", "samples"}, "expected an array");
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const JsonPath at = JsonPath{"curve", "samples"} / i;
    const Json& s = samples[i];
    const double t = d.number(d.member(s, at, "t"), at / "t");
    const Eigen::Vector3d p = d.vec3(d.member(s, at, "p"), at / "p");
    const Eigen::Quaterniond q = unit_wxyz(d, d.member(s, at, "q"), at / "q");
    const auto want = pipeline::evaluate(m.keyframes, t);
    const double dp = (p - want.p).norm();
    if (!(dp <= 1e-6 * (1.0 + want.p.norm())))
      d.fail(at / "p", "curve sample is " + format_double(dp) +
                           " mm off the keyframes' curve at t " + format_double(t));
    if (q.angularDistance(want.q) > 1e-6)
      d.fail(at / "q",
             "curve sample's orientation is off the keyframes' curve at t " + format_double(t));
  }
  m.units = "mm, s";
  m.interpolation = "position bezier3, orientation slerp, outside hold";
  m.count = m.keyframes.size();
  m.t_first = m.keyframes.front().s.t;
  m.t_last = m.keyframes.back().s.t;
  return m;
}

}  // namespace wandrec::emit::detail
