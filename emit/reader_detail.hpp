// SPDX-License-Identifier: MIT
#pragma once
// Internal parts the readers share (emit/reader.hpp): a JSON document that
// names the place of a value in its messages, and the readers of each
// format.
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "emit/reader.hpp"

namespace wandrec::emit::detail {

using Json = nlohmann::json;
// The way from the root to a value: member names and array indices.
using JsonPath = std::vector<std::variant<std::string, std::size_t>>;

// "keyframes[3].q" of a path (empty: "the document").
std::string path_text(const JsonPath& at);

// A parsed JSON text that reports errors at a value's place: line:column
// (lines = true, .gltf and .json) or the byte offset in the file (GLB, the
// text starting at byte `base`).
class JsonDoc {
 public:
  // Parses the text: a syntax error, nesting deeper than 64 or a non-object
  // root throws InputError at its place.
  JsonDoc(std::string_view text, std::string file, bool lines, std::size_t base = 0);

  const Json& root() const { return root_; }
  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const JsonPath& at, const std::string& message) const;
  [[noreturn]] void fail_at_offset(std::size_t offset, const std::string& message) const;

  // Checked access: throw at the value's place when missing or mistyped.
  const Json& member(const Json& obj, const JsonPath& at, const char* key) const;
  const Json* optional(const Json& obj, const char* key) const;
  double number(const Json& v, const JsonPath& at) const;  // finite
  // An unsigned integer up to `max`.
  std::size_t index(const Json& v, const JsonPath& at, std::size_t max) const;
  const std::string& string(const Json& v, const JsonPath& at) const;
  Eigen::Vector3d vec3(const Json& v, const JsonPath& at) const;

 private:
  std::string_view text_;
  std::string file_;
  bool lines_;
  std::size_t base_;
  Json root_;
};

JsonPath operator/(JsonPath p, std::string key);
JsonPath operator/(JsonPath p, std::size_t index);

Motion read_json_motion(std::string_view text, const std::string& file);
Motion read_gltf(std::string_view bytes, const std::string& file, bool binary);
Motion read_bvh(std::string_view text, const std::string& file);

// 1-based line and byte column of offset `off` in `text`.
std::pair<std::size_t, std::size_t> line_col(std::string_view text, std::size_t off);

}  // namespace wandrec::emit::detail
