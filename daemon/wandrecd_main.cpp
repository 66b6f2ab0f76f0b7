// wandrecd: the recorder daemon. At this stage it parses its command line.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "wandrec/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{"wandrecd - records wand motion and pushes animation scripts to an MR server"};
  std::string config = "/etc/wandrec/wandrec.toml";
  app.add_option("-c,--config", config, "configuration file (TOML)")->capture_default_str();
  app.set_version_flag("--version", std::string("wandrecd ") + wandrec::kVersion);
  CLI11_PARSE(app, argc, argv);
  if (!std::filesystem::exists(config)) {
    std::cerr << "wandrecd: config file " << config << " not found\n";
    return 2;
  }
  return 0;
}
