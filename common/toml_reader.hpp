// SPDX-License-Identifier: MIT
#pragma once
// Strict reading of TOML configuration. Every module that takes settings
// from a TOML table (pipeline parameters, cube model, camera intrinsics,
// detector, drivers, daemon) reads them through a TomlReader, so that all of
// them report the same way: a bad value or an unknown key is an InputError
// whose message names the file, line, column and full key:
//
//   wandrec.toml:12:1: pipeline.rd: must be > 0 (got -3)
//
// Usage:
//   TomlReader r(table, "wandrec.toml");
//   double rd = r.get("rd", 50.0);                 // default when absent
//   if (auto cam = r.table("camera")) { ...; cam->finish(); }
//   r.finish();                                     // unknown keys -> error
#include <toml++/toml.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "common/input_error.hpp"

namespace wandrec {

// Parses a whole file; a syntax error becomes an InputError "file:line:col: ...".
toml::table parse_toml_file(const std::filesystem::path& path);
// Parses text; `source` names it in messages.
toml::table parse_toml_text(std::string_view text, std::string source);

class TomlReader {
 public:
  // `prefix` is the dotted path of this table ("" for the root).
  TomlReader(const toml::table& table, std::string source, std::string prefix = "");

  bool has(std::string_view key) const;

  // Typed values. Integers are accepted where a double is wanted. A value of
  // the wrong type is an error. The first form returns `fallback` when absent.
  double get(std::string_view key, double fallback);
  std::int64_t get(std::string_view key, std::int64_t fallback);
  int get(std::string_view key, int fallback);
  bool get(std::string_view key, bool fallback);
  std::string get(std::string_view key, const std::string& fallback);
  std::string get(std::string_view key, const char* fallback);
  std::optional<double> get_double(std::string_view key);
  std::optional<std::int64_t> get_int(std::string_view key);
  std::optional<bool> get_bool(std::string_view key);
  std::optional<std::string> get_string(std::string_view key);

  // Sub-table (absent -> nullopt; present but not a table -> error).
  std::optional<TomlReader> table(std::string_view key);
  // Array (absent -> nullptr; not an array -> error). Marks the key as used.
  const toml::array* array(std::string_view key);
  // A numeric array of exactly `n` numbers, or of any length when n == 0.
  std::optional<std::vector<double>> numbers(std::string_view key, std::size_t n = 0);

  // Error at `key` (or at the table when key is empty), with its position.
  [[noreturn]] void fail(std::string_view key, const std::string& message) const;
  // Error at an arbitrary node of this table (e.g. an array element).
  [[noreturn]] void fail_at(const toml::node& node, std::string_view key,
                            const std::string& message) const;

  // Throws on the first key of this table that was never read.
  void finish() const;

  const std::string& source() const { return source_; }
  std::string full_key(std::string_view key) const;

 private:
  const toml::node* find(std::string_view key);
  [[noreturn]] void fail_at_region(const toml::source_region& r, std::string_view key,
                                   const std::string& message) const;

  const toml::table* table_;
  std::string source_;
  std::string prefix_;
  std::set<std::string, std::less<>> used_;
};

}  // namespace wandrec
