// SPDX-License-Identifier: MIT
#pragma once
// SessionStore: the spool's sessions/ directory. One directory per take,
// named by its session id (UTC time + 96 random bits, e.g.
// 20261212-044512-3fa2c1d09b7e55a0f4e2c871, a valid upload session id), holding
//   session.json   the TakeRecord (written atomically on every move)
//   journal.wjl    the take's pose samples as recorded (daemon/journal.hpp)
//   samples.csv    the recovered raw samples (pipeline CSV format)
//   optimized.csv keyframes.csv reproduced.csv report.json   pipeline output
//   out/           the emitted scripts: exactly the files that are uploaded
//
// A take changes status only through the moves below; each checks the
// status it starts from (take_record.hpp) and throws TakeMoveError naming
// the take, the move and the status when the move is not allowed there, so
// a take never goes back to recording or is uploaded before it is
// processed. Thread-safe: one mutex guards every read-check-write of
// session.json, so the recorder, the processing worker and the uploader's
// callbacks may move the same take.
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "daemon/take_record.hpp"

namespace wandrec::daemon {

// How a take ended (recorder).
struct TakeEnd {
  std::string reason;
  std::int64_t end_ns = 0;
  std::size_t samples = 0;
  std::size_t marks = 0;
  std::size_t unwritten = 0;                         // samples the journal refused (disk full)
  std::optional<FrameCounts> frames = std::nullopt;  // during the take
};

// What processing found and made.
struct ProcessedTake {
  JournalSummary journal;
  std::size_t samples = 0;
  std::size_t samples_lost = 0;  // > 0: the take ends incomplete
  std::vector<SectionRecord> sections;
  std::size_t keyframes = 0;
  nlohmann::json metrics;
  std::vector<std::string> files;
  std::vector<std::string> warnings;
  bool upload_disabled = false;
  double processing_s = 0;
  double total_s = 0;
};

class SessionStore {
 public:
  // Creates <spool>/sessions if missing.
  explicit SessionStore(const std::filesystem::path& spool_dir);

  // A fresh, unique id and its directory with session.json (status
  // recording, created_utc and take_start_ns set).
  std::string create(std::int64_t take_start_ns);
  std::filesystem::path dir(const std::string& id) const { return root_ / id; }

  // The take's record; nullopt when the directory is missing or holds
  // neither a readable session.json nor a journal. A journal without a
  // readable session.json (a crash between creating the two) reads as
  // status recording.
  std::optional<TakeRecord> read(const std::string& id) const;
  // Every take, oldest first (ids sort by time), as read() sees it.
  std::vector<TakeRecord> list() const;

  // The moves. Each returns the record as written; throws TakeMoveError for
  // a move the take's status does not allow, std::runtime_error on I/O.
  TakeRecord recorded(const std::string& id, const TakeEnd& end);
  TakeRecord cancelled(const std::string& id, const TakeEnd& end);
  TakeRecord recovered(const std::string& id);    // recording after a crash
  TakeRecord interrupted(const std::string& id);  // processing cut off by a stop
  TakeRecord processing(const std::string& id);
  // processed, or incomplete when p.samples_lost > 0.
  TakeRecord processed(const std::string& id, const ProcessedTake& p);
  TakeRecord empty(const std::string& id, const JournalSummary& journal, std::size_t samples);
  TakeRecord failed(const std::string& id, const std::string& error);
  // One file acked with its sha256; `last`: no other file of the take is
  // waiting in the outbox, so a processed take becomes uploaded.
  TakeRecord acked(const std::string& id, const std::string& file, const std::string& sha256,
                   bool last);
  // Every file of a processed take left the outbox acked while the daemon
  // was not there to note it (found at start).
  TakeRecord uploaded(const std::string& id);
  TakeRecord upload_failed(const std::string& id, const std::string& file, const std::string& why);

  const std::filesystem::path& root() const { return root_; }

 private:
  TakeRecord move(const std::string& id, TakeMove m, const std::function<void(TakeRecord&)>& note);
  std::optional<TakeRecord> load(const std::string& id) const;
  void write(const TakeRecord& r) const;

  std::filesystem::path root_;
  mutable std::mutex mu_;
};

// UTC wall-clock time as ISO 8601 ("2026-12-12T04:45:12.123Z").
std::string utc_now_iso();

}  // namespace wandrec::daemon
