// SPDX-License-Identifier: MIT
#pragma once
// Small helpers of the emitter tests: a scratch directory in the build tree,
// reading files, running an interpreter and capturing its output.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/programs.hpp"

namespace wandrec::emit::testing {

// A fresh directory under the build tree, removed first if present.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::path(WANDREC_BINARY_DIR) / "test-scratch" / "emit" /
             (std::string(info->test_suite_name()) + "." + info->name()) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

using wandrec::test::CommandResult;
using wandrec::test::run_command;
using wandrec::test::shell_quote;

}  // namespace wandrec::emit::testing
