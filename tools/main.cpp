// SPDX-License-Identifier: MIT
// wandrec: the command-line tool. Subcommands register themselves (command.hpp).
#include <iostream>
#include <map>

#include "tools/command.hpp"
#include "wandrec/version.hpp"

namespace wandrec::tools {
namespace {
std::map<std::string, CommandSetup>& registry() {
  static std::map<std::string, CommandSetup> commands;
  return commands;
}
}  // namespace

bool register_command(const std::string& name, CommandSetup setup) {
  registry().emplace(name, std::move(setup));
  return true;
}

}  // namespace wandrec::tools

namespace {
constexpr int kUsageError = 2;
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"wandrec - record, process and publish wand motion as MR animation scripts"};
  app.set_version_flag("--version", std::string("wandrec ") + wandrec::kVersion);
  app.require_subcommand(0, 1);
  for (auto& [name, setup] : wandrec::tools::registry()) {
    setup(app);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version end parsing with code 0; every bad command line
    // (unknown option, missing or malformed value, failed check) is a
    // usage error, exit 2, whichever CLI11 error it was.
    return app.exit(e) == 0 ? 0 : kUsageError;
  } catch (const wandrec::tools::CommandError& e) {
    std::cerr << "wandrec: " << e.what() << "\n";
    return e.code;
  } catch (const std::exception& e) {
    std::cerr << "wandrec: " << e.what() << "\n";
    return 1;
  }
  if (app.get_subcommands().empty()) {
    std::cout << app.help();
  }
  return 0;
}
