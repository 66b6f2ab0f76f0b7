// SPDX-License-Identifier: MIT
// The executables start, answer --version/--help and reject bad arguments.
#include <gtest/gtest.h>

#include <string>

#include "tests/support/programs.hpp"
#include "wandrec/version.hpp"

namespace {
using wandrec::test::program_command;
using wandrec::test::run_command;
const std::string wandrec_cli = program_command("tools/wandrec");
const std::string wandrecd = program_command("daemon/wandrecd");
}  // namespace

TEST(Cli, VersionNamesTheProjectVersion) {
  auto r = run_command(wandrec_cli + " --version");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find(wandrec::kVersion), std::string::npos) << r.out;
  auto d = run_command(wandrecd + " --version");
  EXPECT_EQ(d.status, 0);
  EXPECT_NE(d.out.find(wandrec::kVersion), std::string::npos) << d.out;
}

TEST(Cli, HelpListsOptions) {
  auto d = run_command(wandrecd + " --help");
  EXPECT_EQ(d.status, 0);
  EXPECT_NE(d.out.find("--config"), std::string::npos) << d.out;
}

TEST(Cli, UnknownOptionFails) {
  EXPECT_NE(run_command(wandrec_cli + " --no-such-flag").status, 0);
  EXPECT_NE(run_command(wandrecd + " --no-such-flag").status, 0);
}
