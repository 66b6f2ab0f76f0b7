// SPDX-License-Identifier: MIT
#include "daemon/logging.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/sinks/systemd_sink.h>
#include <spdlog/spdlog.h>

#include "daemon/service_notify.hpp"

namespace wandrec::daemon {

std::string setup_logging(const std::string& level) {
  std::shared_ptr<spdlog::logger> logger;
  std::string where;
  if (stderr_is_journal()) {
    logger = std::make_shared<spdlog::logger>(
        "wandrecd", std::make_shared<spdlog::sinks::systemd_sink_mt>("wandrecd"));
    logger->set_pattern("%v");
    where = "journald";
  } else {
    logger = std::make_shared<spdlog::logger>(
        "wandrecd", std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
    logger->set_pattern("%Y-%m-%dT%H:%M:%S.%e %^%l%$ %v");
    where = "stderr";
  }
  logger->set_level(spdlog::level::from_str(level));
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  return where;
}

}  // namespace wandrec::daemon
