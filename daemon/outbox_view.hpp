// SPDX-License-Identifier: MIT
#pragma once
// The daemon's look at its outbox (daemon/net/outbox.hpp) from the recorder
// thread: a listing that fails (EIO, out of file descriptors, the directory
// renamed away) is logged once when it starts failing and once when it
// works again, counted, and answered with nullopt, so the caller (a timer
// handler, an ack) tries again later instead of throwing.
//
// Thread-safe (one mutex around the counters).
#include <cstddef>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "daemon/net/outbox.hpp"

namespace wandrec::daemon {

struct OutboxHealth {
  std::size_t errors = 0;  // listings that failed
  std::string last_error;  // "" once a listing works again
};

class OutboxView {
 public:
  explicit OutboxView(net::Outbox& outbox) : outbox_(outbox) {}

  std::optional<std::vector<net::Job>> pending();
  std::optional<std::vector<net::Job>> failed();
  // Pending jobs; the last count listed when listing fails.
  std::size_t pending_count();
  OutboxHealth health() const;

 private:
  template <typename F>
  std::optional<std::vector<net::Job>> look(F&& list);

  net::Outbox& outbox_;
  mutable std::mutex mu_;
  OutboxHealth health_;
  std::size_t last_count_ = 0;
};

}  // namespace wandrec::daemon
