// SPDX-License-Identifier: MIT
#include "daemon/session_store.hpp"

#include <sys/random.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>

#include "common/atomic_file.hpp"

namespace wandrec::daemon {
namespace fs = std::filesystem;

std::string utc_now_iso() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

SessionStore::SessionStore(const fs::path& spool_dir) : root_(spool_dir / "sessions") {
  fs::create_directories(root_);
}

std::string SessionStore::create(std::int64_t take_start_ns) {
  std::lock_guard lock(mu_);
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  for (int attempt = 0; attempt < 100; ++attempt) {
    // 96 random bits from the kernel (getrandom), as 24 hex digits.
    unsigned char bits[12];
    if (::getrandom(bits, sizeof bits, 0) != static_cast<ssize_t>(sizeof bits))
      throw std::runtime_error("cannot draw a session id: getrandom failed");
    char id[96];
    int n = std::snprintf(id, sizeof id, "%04d%02d%02d-%02d%02d%02d-", tm.tm_year + 1900,
                          tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec);
    for (unsigned char b : bits) n += std::snprintf(id + n, sizeof id - n, "%02x", b);
    std::error_code ec;
    if (!fs::create_directory(root_ / id, ec)) {
      if (ec) throw std::runtime_error((root_ / id).string() + ": " + ec.message());
      continue;  // exists: draw again
    }
    TakeRecord r;
    r.id = id;
    r.created_utc = utc_now_iso();
    r.timings.take_start_ns = take_start_ns;
    write(r);
    fsync_directory(root_);
    return id;
  }
  throw std::runtime_error(root_.string() + ": cannot find a free session id");
}

std::optional<TakeRecord> SessionStore::load(const std::string& id) const {
  const fs::path dir = root_ / id;
  std::ifstream in(dir / "session.json");
  if (in) {
    try {
      TakeRecord r = take_record_from_json(nlohmann::json::parse(in));
      r.id = id;
      return r;
    } catch (const std::exception&) {
      // Unreadable: judged by the journal below.
    }
  }
  std::error_code ec;
  if (!fs::exists(dir / "journal.wjl", ec)) return std::nullopt;
  TakeRecord r;
  r.id = id;
  return r;
}

void SessionStore::write(const TakeRecord& r) const {
  write_file_atomic(root_ / r.id / "session.json", to_json(r).dump(2) + "\n");
}

std::optional<TakeRecord> SessionStore::read(const std::string& id) const {
  std::lock_guard lock(mu_);
  return load(id);
}

std::vector<TakeRecord> SessionStore::list() const {
  std::lock_guard lock(mu_);
  std::vector<TakeRecord> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(root_, ec)) {
    if (!e.is_directory()) continue;
    if (auto r = load(e.path().filename().string())) out.push_back(std::move(*r));
  }
  std::sort(out.begin(), out.end(),
            [](const TakeRecord& a, const TakeRecord& b) { return a.id < b.id; });
  return out;
}

TakeRecord SessionStore::move(const std::string& id, TakeMove m,
                              const std::function<void(TakeRecord&)>& note) {
  std::lock_guard lock(mu_);
  std::optional<TakeRecord> r = load(id);
  if (!r) throw std::runtime_error("session " + id + ": no such take in " + root_.string());
  const std::optional<TakeStatus> next = next_status(r->status, m);
  if (!next) {
    throw TakeMoveError("session " + id + ": cannot " + std::string(to_string(m)) +
                        " a take that is " + std::string(to_string(r->status)));
  }
  if (note) note(*r);
  r->status = *next;
  write(*r);
  return *r;
}

namespace {
void note_end(TakeRecord& r, const TakeEnd& end) {
  r.end_reason = end.reason;
  r.samples_recorded = end.samples;
  r.marks = end.marks;
  if (end.unwritten) r.samples_unwritten = end.unwritten;
  if (end.frames) r.frames = end.frames;
  r.recorded_utc = utc_now_iso();
  r.timings.take_end_ns = end.end_ns;
  r.timings.take_duration_s = static_cast<double>(end.end_ns - r.timings.take_start_ns) * 1e-9;
}
}  // namespace

TakeRecord SessionStore::recorded(const std::string& id, const TakeEnd& end) {
  return move(id, TakeMove::Record, [&](TakeRecord& r) { note_end(r, end); });
}

TakeRecord SessionStore::cancelled(const std::string& id, const TakeEnd& end) {
  return move(id, TakeMove::Cancel, [&](TakeRecord& r) { note_end(r, end); });
}

TakeRecord SessionStore::recovered(const std::string& id) {
  return move(id, TakeMove::Recover, [](TakeRecord& r) {
    r.recovered = true;
    r.end_reason = "recovered";
  });
}

TakeRecord SessionStore::interrupted(const std::string& id) {
  return move(id, TakeMove::Interrupt, nullptr);
}

TakeRecord SessionStore::processing(const std::string& id) {
  return move(id, TakeMove::StartProcessing, nullptr);
}

TakeRecord SessionStore::processed(const std::string& id, const ProcessedTake& p) {
  const TakeMove m = p.samples_lost ? TakeMove::FinishIncomplete : TakeMove::Finish;
  return move(id, m, [&](TakeRecord& r) {
    r.journal = p.journal;
    r.samples = p.samples;
    if (p.samples_lost) r.samples_lost = p.samples_lost;
    r.sections = p.sections;
    r.keyframes = p.keyframes;
    r.metrics = p.metrics;
    r.files = p.files;
    r.warnings = p.warnings;
    r.upload_disabled = p.upload_disabled;
    r.timings.processing_s = p.processing_s;
    r.timings.total_s = p.total_s;
    r.processed_utc = utc_now_iso();
  });
}

TakeRecord SessionStore::empty(const std::string& id, const JournalSummary& journal,
                               std::size_t samples) {
  return move(id, TakeMove::FindEmpty, [&](TakeRecord& r) {
    r.journal = journal;
    r.samples = samples;
    r.processed_utc = utc_now_iso();
  });
}

TakeRecord SessionStore::failed(const std::string& id, const std::string& error) {
  return move(id, TakeMove::Fail, [&](TakeRecord& r) {
    r.error = error;
    r.processed_utc = utc_now_iso();
  });
}

TakeRecord SessionStore::acked(const std::string& id, const std::string& file,
                               const std::string& sha256, bool last) {
  return move(id, last ? TakeMove::AckLast : TakeMove::Ack, [&](TakeRecord& r) {
    r.uploaded[file] = sha256;
    if (last && r.status == TakeStatus::Processed) r.uploaded_utc = utc_now_iso();
  });
}

TakeRecord SessionStore::uploaded(const std::string& id) {
  return move(id, TakeMove::AckLast, [](TakeRecord& r) {
    if (r.status == TakeStatus::Processed) r.uploaded_utc = utc_now_iso();
  });
}

TakeRecord SessionStore::upload_failed(const std::string& id, const std::string& file,
                                       const std::string& why) {
  return move(id, TakeMove::RejectUpload, [&](TakeRecord& r) { r.upload_rejected[file] = why; });
}

}  // namespace wandrec::daemon
