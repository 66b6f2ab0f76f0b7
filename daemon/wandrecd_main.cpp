// SPDX-License-Identifier: MIT
// wandrecd: the recorder daemon (docs/daemon.md). Reads the config, then
// records takes from the configured camera and buttons, processes them and
// pushes the scripts to the MR server until SIGTERM.
#include <malloc.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <iostream>

#include "daemon/config.hpp"
#include "daemon/config_check.hpp"
#include "daemon/daemon.hpp"
#include "daemon/logging.hpp"
#include "wandrec/version.hpp"

int main(int argc, char** argv) {
  // glibc gives each thread that allocates its own arena (up to 8 per
  // core), and each keeps the top of its peak: the camera, tracker and
  // processing threads would hold about 2 MB more between them. The
  // daemon's threads allocate at frame rate at most, so two arenas cost
  // nothing measurable (docs/tracking.md: memory). Before any thread.
  mallopt(M_ARENA_MAX, 2);
  CLI::App app{"wandrecd - records wand motion and pushes animation scripts to an MR server"};
  std::string config_path = "/etc/wandrec/wandrec.toml";
  bool check = false;
  wandrec::daemon::DaemonOptions options;
  app.add_option("-c,--config", config_path, "configuration file (TOML, docs/config.md)")
      ->capture_default_str();
  app.add_flag("--check-config", check,
               "validate the configuration (and the replay files it names), print a summary, exit");
  app.add_flag("--once", options.once,
               "exit once a replayed camera ended and every take is processed and uploaded "
               "(exit code 1 if one failed)");
  app.set_version_flag("--version", std::string("wandrecd ") + wandrec::kVersion);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // a bad command line is a usage error, exit 2
  }

  wandrec::daemon::DaemonConfig config;
  try {
    config = wandrec::daemon::load_config(config_path);
  } catch (const std::exception& e) {
    std::cerr << "wandrecd: " << e.what() << "\n";
    return 2;
  }
  if (check) {
    try {
      wandrec::daemon::check_inputs(config);
    } catch (const std::exception& e) {
      std::cerr << "wandrecd: " << e.what() << "\n";
      return 2;
    }
    std::cout << wandrec::daemon::summary(config);
    return 0;
  }
  // A file grown past RLIMIT_FSIZE is a failed write (the journal counts
  // the samples it refused), not the end of the daemon.
  std::signal(SIGXFSZ, SIG_IGN);
  const std::string log_to = wandrec::daemon::setup_logging(config.log_level);
  try {
    wandrec::daemon::Daemon daemon(std::move(config), options);
    spdlog::info("wandrecd {} (config {}, logging to {})", wandrec::kVersion, config_path, log_to);
    return daemon.run();
  } catch (const std::exception& e) {
    spdlog::critical("{}", e.what());
    return 2;
  }
}
