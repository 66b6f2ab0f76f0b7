// SPDX-License-Identifier: MIT
#pragma once
// The session journal: every pose sample of a take, appended to disk as it
// is produced, so that a crash or power cut loses (almost) nothing.
//
// Format (text, one record per line, docs/daemon.md):
//   <payload> *<crc32 of payload, 8 lower-case hex digits>\n
// payloads:
//   wandrec-journal 1 <session id> <take start ns>      header, first line
//   S <ts ns> <px> <py> <pz> <qw> <qx> <qy> <qz>          pose sample (mm)
//   M <ts ns> open|close                                 smoothing-section mark
//   L <n>                                                n samples refused so far
//   E <ts ns> <reason>                                   end of take
// Timestamps are CLOCK_MONOTONIC ns; numbers use the round-trip format.
//
// Durability: append() hands each record to the kernel at once (write(2)),
// so a killed process loses nothing that was appended; sync() makes it
// durable (fdatasync) and the owner calls it at least every 100 ms while
// recording; close() fsyncs. A write that fails part-way (disk full) is
// cut back to the last complete record, so the records appended after it
// are intact; the next sample that fits is preceded by an L record with
// the number of samples refused so far in the take, so that a crash after
// a full disk still knows the take is short. Recovery (read_journal) skips
// a record that is incomplete,
// fails its checksum or is malformed, and keeps every good one around it.
//
// Threads: a JournalWriter belongs to one thread (the recorder's).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace wandrec::daemon {

struct JournalSample {
  std::int64_t ts_ns = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

struct JournalMark {
  std::int64_t ts_ns = 0;
  bool open = true;
};

struct JournalEnd {
  std::int64_t ts_ns = 0;
  std::string reason;  // stop, cancel, end-of-stream, shutdown
};

class JournalWriter {
 public:
  // Creates `path` (must not exist) and writes the header; throws
  // std::runtime_error naming the path on failure.
  JournalWriter(const std::filesystem::path& path, const std::string& session_id,
                std::int64_t start_ns);
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;

  void append(const JournalSample& s);
  void append(const JournalMark& m);
  void append(const JournalEnd& e);
  // fdatasync when something was appended since the last sync.
  void sync();
  // fsync and close (idempotent; the destructor does it too).
  void close();

  std::size_t records() const { return records_; }
  // Appends that failed (their records are not in the file).
  std::size_t failed() const { return failed_; }
  // Sample appends that failed.
  std::size_t refused_samples() const { return refused_samples_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  void write_record(const std::string& payload);

  std::filesystem::path path_;
  int fd_ = -1;
  std::size_t size_ = 0;  // bytes of complete records written
  bool torn_ = false;     // a partial record could not be cut off
  std::size_t failed_ = 0;
  std::size_t refused_samples_ = 0;
  std::size_t noted_refused_ = 0;  // the count of the last L record written
  bool dirty_ = false;
  std::size_t records_ = 0;
};

struct JournalContents {
  std::string session_id;
  std::int64_t start_ns = 0;
  std::vector<JournalSample> samples;
  std::vector<JournalMark> marks;
  std::optional<JournalEnd> end;
  std::size_t good_bytes = 0;       // length of the intact prefix
  std::size_t total_bytes = 0;      // file size
  std::size_t skipped_records = 0;  // incomplete, corrupt or malformed
  std::size_t refused_samples = 0;  // the largest L record: samples the disk refused
  // Where the first bad record is, "file:line: byte N: what" ("" when intact).
  std::string tail_error;
};

// Reads every good record of a journal, skipping bad ones (each record has
// its own checksum). Throws wandrec::InputError naming the file (and line 1)
// when the file cannot be read or its header is bad (then nothing is usable).
JournalContents read_journal(const std::filesystem::path& path);

// One record as it is written (payload + checksum + newline), for tests.
std::string journal_record(const std::string& payload);

}  // namespace wandrec::daemon
