// SPDX-License-Identifier: MIT
// The executables start, answer --version/--help and reject bad arguments.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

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

// Every bad command line is a usage error, exit 2 (not CLI11's own codes
// 105..109, not 127 for no such program, not a crash), with CLI11's message
// naming the option.
TEST(Cli, EveryBadCommandLineExits2) {
  constexpr int kUsageError = 2;
  const std::string kCube = std::string(WANDREC_SOURCE_DIR) + "/config/cube-50mm.toml";
  for (const std::string& program : {wandrec_cli, wandrecd}) {
    const auto r = run_command(program + " --no-such-flag");
    EXPECT_EQ(r.status, kUsageError) << program << ": " << r.out;
    EXPECT_NE(r.out.find("--no-such-flag"), std::string::npos) << r.out;
  }
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"process --in /dev/null --out d --call-start x", "--call-start"},  // not a number
      {"process --in /dev/null --out d --bvh-rate 60x", "--bvh-rate"},
      {"process --out d", "--in is required"},  // missing option
      {"track --frames /nonexistent --cube " + kCube + " --camera " + kCube + " --out p",
       "/nonexistent"},                       // a check
      {"calibrate", "--frames is required"},  // found in the command's callback
      {"calibrate world --camera /nonexistent --tag-size 80", "/nonexistent"},
      {"no-such-command", "no-such-command"},
  };
  for (const auto& [args, says] : bad) {
    const auto r = run_command(wandrec_cli + " " + args);
    EXPECT_EQ(r.status, kUsageError) << args << ": " << r.out;
    EXPECT_NE(r.out.find(says), std::string::npos) << args << ": " << r.out;
  }
  const auto d = run_command(wandrecd + " --config");  // an option without its value
  EXPECT_EQ(d.status, kUsageError) << d.out;
  EXPECT_EQ(run_command(wandrec_cli + " process --help").status, 0);
}

TEST(Cli, WandrecdExits2ForAMissingConfiguration) {
  const auto r = run_command(wandrecd + " --check-config --config /nonexistent/wandrec.toml");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("/nonexistent/wandrec.toml"), std::string::npos) << r.out;
}
