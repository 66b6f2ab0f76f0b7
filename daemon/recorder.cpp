// SPDX-License-Identifier: MIT
#include "daemon/recorder.hpp"

#include <spdlog/spdlog.h>

#include "drivers/clock.hpp"

namespace wandrec::daemon {

Recorder::Recorder(asio::io_context& io, SessionStore& store, ButtonMap buttons,
                   std::chrono::milliseconds journal_sync, FinishedFn on_finished)
    : store_(store),
      machine_(std::move(buttons)),
      sync_every_(journal_sync),
      on_finished_(std::move(on_finished)),
      timer_(io) {}

Recorder::~Recorder() {
  if (journal_) {
    try {
      journal_->close();
    } catch (const std::exception& e) {
      spdlog::error("journal of {}: {}", session_, e.what());
    }
  }
}

void Recorder::on_event(const drivers::ButtonEvent& e) {
  spdlog::debug("button {} {} at {}", e.button,
                e.action == drivers::ButtonAction::Press ? "press" : "release", e.timestamp_ns);
  if (e.timestamp_ns > last_ts_) last_ts_ = e.timestamp_ns;
  apply(machine_.on_event(e), "stop");
}

void Recorder::on_pose(std::int64_t ts_ns, const pipeline::Sample& s) {
  if (ts_ns > last_ts_) last_ts_ = ts_ns;
  apply(machine_.on_time(ts_ns), "long-press");
  if (!journal_ || !machine_.accepts(ts_ns)) return;
  try {
    journal_->append(JournalSample{ts_ns, s.p, s.q});
    ++samples_;
  } catch (const std::exception& e) {
    if (unwritten_++ == 0) spdlog::error("session {}: {}", session_, e.what());
    error_ = e.what();
  }
}

std::string Recorder::start_now() {
  const std::int64_t ts = std::max(drivers::monotonic_ns(), last_ts_);
  apply(machine_.force_start(ts), "stop");
  return machine_.take_open() ? session_ : std::string();
}

std::string Recorder::stop_now(const std::string& reason) {
  std::string id = machine_.take_open() ? session_ : std::string();
  apply(machine_.force_stop(std::max(drivers::monotonic_ns(), last_ts_)), reason);
  return id;
}

void Recorder::apply(const std::vector<TakeAction>& actions, const std::string& end_reason) {
  for (const TakeAction& a : actions) {
    switch (a.kind) {
      case TakeAction::StartTake: begin(a.ts_ns); break;
      case TakeAction::StopTake: end(a.ts_ns, false, end_reason); break;
      case TakeAction::CancelTake: end(a.ts_ns, true, "cancel"); break;
      case TakeAction::MarkOpen:
      case TakeAction::MarkClose:
        if (journal_) {
          try {
            journal_->append(JournalMark{a.ts_ns, a.kind == TakeAction::MarkOpen});
            ++marks_;
            spdlog::info("session {}: section {} ", session_,
                         a.kind == TakeAction::MarkOpen ? "opened" : "closed");
          } catch (const std::exception& e) {
            error_ = e.what();
            spdlog::error("{}", e.what());
          }
        }
        break;
      case TakeAction::None: break;
    }
  }
}

void Recorder::begin(std::int64_t ts) {
  samples_ = 0;
  unwritten_ = 0;
  marks_ = 0;
  start_ns_ = ts;
  if (counts_) counts_at_start_ = counts_();
  try {
    session_ = store_.create(ts);
    journal_ = std::make_unique<JournalWriter>(store_.dir(session_) / "journal.wjl", session_, ts);
    error_.clear();
    spdlog::info("session {}: recording", session_);
    arm_sync();
  } catch (const std::exception& e) {
    error_ = e.what();
    spdlog::error("cannot start a take: {}", e.what());
    journal_.reset();
  }
}

void Recorder::end(std::int64_t ts, bool cancelled, const std::string& reason) {
  timer_.cancel();
  if (!journal_) return;
  const std::string id = session_;
  try {
    journal_->append(JournalEnd{ts, reason});
    journal_->close();
  } catch (const std::exception& e) {
    error_ = e.what();
    spdlog::error("{}", e.what());
  }
  journal_.reset();
  const double duration = static_cast<double>(ts - start_ns_) * 1e-9;
  try {
    TakeEnd how{reason, ts, samples_, marks_, unwritten_, std::nullopt};
    if (counts_) how.frames = counts_() - counts_at_start_;
    if (cancelled) {
      store_.cancelled(id, how);
    } else {
      store_.recorded(id, how);
    }
  } catch (const std::exception& e) {
    spdlog::error("session {}: {}", id, e.what());
  }
  spdlog::info("session {}: {} after {:.2f} s, {} samples", id,
               to_string(cancelled ? TakeStatus::Cancelled : TakeStatus::Recorded), duration,
               samples_);
  if (unwritten_) spdlog::warn("session {}: {} samples could not be journaled", id, unwritten_);
  if (!cancelled && on_finished_) on_finished_(id);
}

void Recorder::arm_sync() {
  timer_.expires_after(sync_every_);
  timer_.async_wait([this](const std::error_code& ec) {
    if (ec || !journal_) return;
    try {
      journal_->sync();
    } catch (const std::exception& e) {
      error_ = e.what();
      spdlog::error("{}", e.what());
    }
    apply(machine_.on_time(drivers::monotonic_ns()), "long-press");
    if (journal_) arm_sync();
  });
}

}  // namespace wandrec::daemon
