// SPDX-License-Identifier: MIT
#pragma once
// Subcommand registry of the `wandrec` CLI. Each subcommand lives in its own
// file tools/cmd_<name>.cpp and registers itself at static-initialisation
// time:
//
//   static const bool registered = wandrec::tools::register_command(
//       "process", [](CLI::App& app) {
//         auto* sub = app.add_subcommand("process", "one-line description");
//         auto opts = std::make_shared<Options>();
//         sub->add_option(...);
//         sub->callback([opts] { run(*opts); });  // throw on failure
//       });
//
// A callback reports failure by throwing: CommandError carries an exit code
// (default 1); any std::exception becomes "wandrec: <what>" and exit 1; a
// CLI::ParseError (a bad command line, also when found in a callback) is
// printed by CLI11 and exits 2.
#include <CLI/CLI.hpp>
#include <functional>
#include <stdexcept>
#include <string>

namespace wandrec::tools {

using CommandSetup = std::function<void(CLI::App&)>;

bool register_command(const std::string& name, CommandSetup setup);

class CommandError : public std::runtime_error {
 public:
  explicit CommandError(const std::string& what, int exit_code = 1)
      : std::runtime_error(what), code(exit_code) {}
  int code;
};

}  // namespace wandrec::tools
