// SPDX-License-Identifier: MIT
#include "daemon/outbox_view.hpp"

#include <spdlog/spdlog.h>

namespace wandrec::daemon {

template <typename F>
std::optional<std::vector<net::Job>> OutboxView::look(F&& list) {
  try {
    std::vector<net::Job> jobs = list();
    std::lock_guard lock(mu_);
    if (!health_.last_error.empty()) {
      spdlog::info("outbox: listing works again after {} failures", health_.errors);
      health_.last_error.clear();
    }
    return jobs;
  } catch (const std::exception& e) {
    std::lock_guard lock(mu_);
    if (health_.last_error.empty()) spdlog::error("outbox: {} (retrying)", e.what());
    ++health_.errors;
    health_.last_error = e.what();
    return std::nullopt;
  }
}

std::optional<std::vector<net::Job>> OutboxView::pending() {
  return look([this] { return outbox_.pending(); });
}

std::optional<std::vector<net::Job>> OutboxView::failed() {
  return look([this] { return outbox_.failed(); });
}

std::size_t OutboxView::pending_count() {
  const auto jobs = pending();
  std::lock_guard lock(mu_);
  if (jobs) last_count_ = jobs->size();
  return last_count_;
}

OutboxHealth OutboxView::health() const {
  std::lock_guard lock(mu_);
  return health_;
}

}  // namespace wandrec::daemon
