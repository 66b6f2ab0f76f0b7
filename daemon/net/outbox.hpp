// SPDX-License-Identifier: MIT
#pragma once
// On-disk upload outbox: a directory (under the daemon's spool) holding one
// file per pending upload ("job"). A job file is a one-line header holding
// the SHA-256 of the content, taken at enqueue ("wandrec-outbox 1 sha256
// <64 hex digits>\n"), then a copy of the file to send; it is named
// "<seq>+<session id>+<file name>" (seq: 16 decimal digits, the order of
// enqueueing; '+' cannot occur in session ids or names). read() checks the
// content against that hash, so a job corrupted on disk is never sent as
// if it were the take. Jobs are written
// with write_file_atomic (temporary file, fsync, rename, directory fsync), so
// after a crash a job is either complete or absent; they survive restarts and
// leave only through complete() (after the server's ack) or fail() (after a
// permanent rejection: moved to failed/, the reason in failed/reason+<job>).
//
// Thread-safe: every method locks an internal mutex, so the daemon may
// enqueue while the uploader thread takes and completes jobs. Only one Outbox
// object (one process) may use a directory at a time.
#include <cstdint>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace wandrec::net {

struct Job {
  std::uint64_t seq = 0;
  std::string session_id;
  std::string name;            // file name on the server
  std::filesystem::path path;  // the job file holding the content
  std::uint64_t size = 0;      // bytes of content
};

// A job file whose content does not match the SHA-256 stored at enqueue (or
// whose header is damaged).
class CorruptJob : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Outbox {
 public:
  // Creates the directory (and failed/) if missing; removes temporary files
  // a crash left behind. A pending job file without the header line (one
  // written by a version without hashes: its first bytes differ from the
  // header's in more than 3 places, where a damaged header differs in a few)
  // gets the header with the SHA-256 of its content as it is now, logged,
  // and is then sent like any other job. Throws std::runtime_error naming
  // the path.
  explicit Outbox(std::filesystem::path dir);

  // Copies `file` into the outbox as a job for session `session_id`, named
  // file.filename() on the server. A pending job with the same session id
  // and name is replaced (the newer content wins). Throws
  // std::invalid_argument if the session id or the file name breaks the
  // protocol's name rule, std::runtime_error on I/O errors.
  Job enqueue(const std::string& session_id, const std::filesystem::path& file);
  // The same with the content given directly.
  Job enqueue_content(const std::string& session_id, const std::string& name,
                      std::string_view content);

  // Pending jobs, oldest first (re-read from the directory each call).
  std::vector<Job> pending() const;
  std::size_t pending_count() const;

  // Removes the job (after its ack). Removing an absent job is a no-op.
  void complete(const Job& job);
  // Moves the job to failed/, with `reason` in failed/reason+<job file name>.
  void fail(const Job& job, const std::string& reason);
  // Jobs in failed/, oldest first.
  std::vector<Job> failed() const;
  // The reason kept by fail() for a job in failed/ (a fixed text when none
  // was kept).
  std::string failed_reason(const Job& job) const;

  // Reads a job's content and checks it against the stored SHA-256. Throws
  // CorruptJob when they differ, std::runtime_error naming the path when
  // the file cannot be read.
  static std::string read(const Job& job);

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::vector<Job> scan(const std::filesystem::path& dir) const;
  void add_header_if_missing(const Job& job);
  // failed/reason+<job file name>
  std::filesystem::path reason_path(const Job& job) const;

  std::filesystem::path dir_;
  mutable std::mutex mutex_;
  std::uint64_t next_seq_ = 0;
};

}  // namespace wandrec::net
