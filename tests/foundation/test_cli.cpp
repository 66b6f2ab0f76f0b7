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

// CLI11's ExtrasError (CLI::ExitCodes::ExtrasError): not 127 (no such
// program), not a crash, not the exit code of a command that ran.
TEST(Cli, UnknownOptionFails) {
  constexpr int kExtrasError = 109;
  for (const std::string& program : {wandrec_cli, wandrecd}) {
    const auto r = run_command(program + " --no-such-flag");
    EXPECT_EQ(r.status, kExtrasError) << program << ": " << r.out;
    EXPECT_NE(r.out.find("--no-such-flag"), std::string::npos) << r.out;
  }
}

TEST(Cli, WandrecdExits2ForAMissingConfiguration) {
  const auto r = run_command(wandrecd + " --check-config --config /nonexistent/wandrec.toml");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("/nonexistent/wandrec.toml"), std::string::npos) << r.out;
}
