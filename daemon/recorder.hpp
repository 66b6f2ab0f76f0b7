// SPDX-License-Identifier: MIT
#pragma once
// Recorder: the take in progress. Feeds button events and poses through the
// TakeMachine, creates the session directory and its journal when a take
// starts, appends every accepted pose, syncs the journal every
// `journal_sync` (<= 100 ms) while recording, and closes it (fsync) when
// the take ends. A finished take is handed to `on_finished(id)` for
// processing; a cancelled one is kept on disk with status "cancelled".
//
// Threads: everything runs on the io_context the Recorder was made with
// (the daemon posts samples and events there), so the state has a single
// writer. status() must be called on that thread too.
#include <asio/io_context.hpp>
#include <asio/steady_timer.hpp>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "daemon/journal.hpp"
#include "daemon/session_store.hpp"
#include "daemon/take_machine.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::daemon {

class Recorder {
 public:
  using FinishedFn = std::function<void(const std::string& id)>;

  Recorder(asio::io_context& io, SessionStore& store, ButtonMap buttons,
           std::chrono::milliseconds journal_sync, FinishedFn on_finished);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  void on_event(const drivers::ButtonEvent& e);
  // A tracked pose at its frame's capture time (`s.t` is not used).
  void on_pose(std::int64_t ts_ns, const pipeline::Sample& s);
  // Control socket / shutdown: start a take now, stop the open take.
  // Return the session id concerned ("" when nothing happened).
  std::string start_now();
  std::string stop_now(const std::string& reason);

  bool take_open() const { return machine_.take_open(); }
  const std::string& session() const { return session_; }
  std::size_t samples() const { return samples_; }
  // The camera's frame counters (frames, tracked, late, dropped) since the
  // daemon started; a take records how far they moved while it was open.
  void set_frame_counts(std::function<FrameCounts()> counts) { counts_ = std::move(counts); }
  // Last error of the journal (disk full, ...), "" when healthy.
  const std::string& error() const { return error_; }

 private:
  void apply(const std::vector<TakeAction>& actions, const std::string& end_reason);
  void begin(std::int64_t ts);
  void end(std::int64_t ts, bool cancelled, const std::string& reason);
  void arm_sync();

  SessionStore& store_;
  TakeMachine machine_;
  std::chrono::milliseconds sync_every_;
  FinishedFn on_finished_;
  asio::steady_timer timer_;
  std::unique_ptr<JournalWriter> journal_;
  std::string session_;
  std::size_t samples_ = 0;
  std::size_t unwritten_ = 0;  // samples the journal refused
  std::size_t marks_ = 0;
  std::int64_t start_ns_ = 0;
  std::function<FrameCounts()> counts_;
  FrameCounts counts_at_start_;
  std::int64_t last_ts_ = 0;
  std::string error_;
};

}  // namespace wandrec::daemon
