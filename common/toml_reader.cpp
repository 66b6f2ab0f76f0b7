// SPDX-License-Identifier: MIT
#include "common/toml_reader.hpp"

#include <utility>

namespace wandrec {
namespace {
std::string describe(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    default: return "a date/time";
  }
}
}  // namespace

toml::table parse_toml_text(std::string_view text, std::string source) {
  try {
    return toml::parse(text, std::move(source));  // toml++ keeps the name for its errors
  } catch (const toml::parse_error& e) {
    throw InputError(e.source().path ? *e.source().path : std::string(), e.source().begin.line,
                     e.source().begin.column, std::string(e.description()));
  }
}

toml::table parse_toml_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(path.string(), "no such file");
  }
  try {
    return toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    throw InputError(path.string(), e.source().begin.line, e.source().begin.column,
                     std::string(e.description()));
  }
}

TomlReader::TomlReader(const toml::table& table, std::string source, std::string prefix)
    : table_(&table), source_(std::move(source)), prefix_(std::move(prefix)) {}

std::string TomlReader::full_key(std::string_view key) const {
  if (prefix_.empty()) return std::string(key);
  if (key.empty()) return prefix_;
  return prefix_ + "." + std::string(key);
}

void TomlReader::fail_at_region(const toml::source_region& r, std::string_view key,
                                const std::string& message) const {
  throw InputError(source_, r.begin.line, r.begin.column, full_key(key) + ": " + message);
}

void TomlReader::fail(std::string_view key, const std::string& message) const {
  const toml::node* n = key.empty() ? nullptr : table_->get(key);
  const auto& region = n ? n->source() : table_->source();
  fail_at_region(region, key, message);
}

void TomlReader::fail_at(const toml::node& node, std::string_view key,
                         const std::string& message) const {
  fail_at_region(node.source(), key, message);
}

bool TomlReader::has(std::string_view key) const {
  return table_->contains(key);
}

const toml::node* TomlReader::find(std::string_view key) {
  const toml::node* n = table_->get(key);
  if (n) used_.emplace(key);
  return n;
}

std::optional<double> TomlReader::get_double(std::string_view key) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  if (auto d = n->as_floating_point()) return d->get();
  if (auto i = n->as_integer()) return static_cast<double>(i->get());
  fail(key, "expected a number, got " + describe(*n));
}

std::optional<std::int64_t> TomlReader::get_int(std::string_view key) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  if (auto i = n->as_integer()) return i->get();
  fail(key, "expected an integer, got " + describe(*n));
}

std::optional<bool> TomlReader::get_bool(std::string_view key) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  if (auto b = n->as_boolean()) return b->get();
  fail(key, "expected true or false, got " + describe(*n));
}

std::optional<std::string> TomlReader::get_string(std::string_view key) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  if (auto s = n->as_string()) return s->get();
  fail(key, "expected a string, got " + describe(*n));
}

double TomlReader::get(std::string_view key, double fallback) {
  return get_double(key).value_or(fallback);
}
std::int64_t TomlReader::get(std::string_view key, std::int64_t fallback) {
  return get_int(key).value_or(fallback);
}
int TomlReader::get(std::string_view key, int fallback) {
  auto v = get_int(key);
  if (!v) return fallback;
  if (*v < INT32_MIN || *v > INT32_MAX) fail(key, "integer out of range");
  return static_cast<int>(*v);
}
bool TomlReader::get(std::string_view key, bool fallback) {
  return get_bool(key).value_or(fallback);
}
std::string TomlReader::get(std::string_view key, const std::string& fallback) {
  return get_string(key).value_or(fallback);
}
std::string TomlReader::get(std::string_view key, const char* fallback) {
  return get_string(key).value_or(std::string(fallback));
}

std::optional<TomlReader> TomlReader::table(std::string_view key) {
  const toml::node* n = find(key);
  if (!n) return std::nullopt;
  const toml::table* t = n->as_table();
  if (!t) fail(key, "expected a table, got " + describe(*n));
  return TomlReader(*t, source_, full_key(key));
}

const toml::array* TomlReader::array(std::string_view key) {
  const toml::node* n = find(key);
  if (!n) return nullptr;
  const toml::array* a = n->as_array();
  if (!a) fail(key, "expected an array, got " + describe(*n));
  return a;
}

std::optional<std::vector<double>> TomlReader::numbers(std::string_view key, std::size_t n) {
  const toml::array* a = array(key);
  if (!a) return std::nullopt;
  if (n != 0 && a->size() != n) {
    fail(key, "expected " + std::to_string(n) + " numbers, got " + std::to_string(a->size()));
  }
  std::vector<double> out;
  for (const toml::node& e : *a) {
    if (auto d = e.as_floating_point()) {
      out.push_back(d->get());
    } else if (auto i = e.as_integer()) {
      out.push_back(static_cast<double>(i->get()));
    } else {
      fail_at(e, key, "expected a number, got " + describe(e));
    }
  }
  return out;
}

void TomlReader::finish() const {
  for (auto&& [k, v] : *table_) {
    if (!used_.contains(k.str())) {
      fail_at_region(k.source(), k.str(), "unknown key");
    }
  }
}

}  // namespace wandrec
