#pragma once
// SessionStore: the spool's sessions/ directory. One directory per take,
// named by its session id (UTC time + random suffix, e.g.
// 20261212-044512-3fa2, a valid upload session id), holding
//   session.json   status and timings (written atomically on every change)
//   journal.wjl    the take's pose samples as recorded (daemon/journal.hpp)
//   samples.csv    the recovered raw samples (pipeline CSV format)
//   optimized.csv keyframes.csv reproduced.csv report.json   pipeline output
//   out/           the emitted scripts: exactly the files that are uploaded
//
// Status life cycle: recording -> recorded -> processing -> processed
// (enqueued) -> uploaded; or cancelled (kept, not processed), empty (no
// samples), failed (error message kept). Thread-safe: one mutex guards every
// session.json read-modify-write, so the recorder, the processing worker and
// the uploader's callbacks may update the same session.
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace wandrec::daemon {

struct SessionInfo {
  std::string id;
  std::string status;
  nlohmann::json json;  // the whole session.json
};

class SessionStore {
 public:
  // Creates <spool>/sessions if missing.
  explicit SessionStore(std::filesystem::path spool_dir);

  // A fresh, unique id and its directory with session.json {status: recording}.
  std::string create(const nlohmann::json& initial);
  std::filesystem::path dir(const std::string& id) const { return root_ / id; }

  // Merges `patch` into session.json (top-level keys replaced) and writes it
  // atomically; returns the result. Throws std::runtime_error on I/O errors.
  nlohmann::json update(const std::string& id, const nlohmann::json& patch);
  // session.json, or nullopt when the directory or the file is missing/bad.
  std::optional<nlohmann::json> read(const std::string& id) const;

  // Every session, oldest first (ids sort by time). A directory with a
  // journal but no readable session.json is reported with status "recording"
  // (a crash between creating the two).
  std::vector<SessionInfo> list() const;

  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;
  mutable std::mutex mu_;
};

// UTC wall-clock time as ISO 8601 ("2026-12-12T04:45:12.123Z").
std::string utc_now_iso();

}  // namespace wandrec::daemon
