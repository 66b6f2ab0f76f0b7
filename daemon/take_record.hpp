// SPDX-License-Identifier: MIT
#pragma once
// A take's record: its status in the life cycle and what the recorder, the
// processing and the uploads noted about it. Stored as session.json in the
// take's directory (SessionStore); to_json/take_record_from_json keep the
// file's keys (docs/daemon.md, "session.json").
//
// Life cycle (TakeMove, next_status):
//   recording --record--> recorded --start_processing--> processing
//   recording --cancel--> cancelled        (kept, never processed)
//   recording --recover--> recorded        (found open after a crash)
//   processing --interrupt--> recorded     (daemon stopped mid-processing)
//   processing --finish--> processed | --find_empty--> empty | --fail--> failed
//   processing --finish_incomplete--> incomplete  (samples were lost; its
//                                          files are uploaded, the status stays)
//   processing|processed|incomplete|upload-failed --ack--> same status
//   processed --ack_last--> uploaded       (every file acked)
//   processing|processed|incomplete|upload-failed --reject_upload--> upload-failed
// Every other move is refused: next_status() returns nullopt and
// SessionStore throws TakeMoveError naming the take and both statuses.
#include <cstddef>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace wandrec::daemon {

enum class TakeStatus {
  Recording,
  Recorded,
  Cancelled,
  Processing,
  Processed,
  Empty,
  Failed,
  Uploaded,
  UploadFailed,
  Incomplete,
};

inline constexpr TakeStatus kAllTakeStatuses[] = {
    TakeStatus::Recording,    TakeStatus::Recorded,   TakeStatus::Cancelled, TakeStatus::Processing,
    TakeStatus::Processed,    TakeStatus::Empty,      TakeStatus::Failed,    TakeStatus::Uploaded,
    TakeStatus::UploadFailed, TakeStatus::Incomplete,
};

// The session.json spelling: recording, recorded, cancelled, processing,
// processed, empty, failed, uploaded, upload-failed, incomplete.
std::string_view to_string(TakeStatus s);
std::optional<TakeStatus> take_status_from_string(std::string_view s);

// Work is still to be done on the take (record, process) before it settles.
bool awaits_processing(TakeStatus s);

enum class TakeMove {
  Record,
  Cancel,
  Recover,
  Interrupt,
  StartProcessing,
  Finish,
  FinishIncomplete,
  FindEmpty,
  Fail,
  Ack,
  AckLast,
  RejectUpload,
};

inline constexpr TakeMove kAllTakeMoves[] = {
    TakeMove::Record,
    TakeMove::Cancel,
    TakeMove::Recover,
    TakeMove::Interrupt,
    TakeMove::StartProcessing,
    TakeMove::Finish,
    TakeMove::FinishIncomplete,
    TakeMove::FindEmpty,
    TakeMove::Fail,
    TakeMove::Ack,
    TakeMove::AckLast,
    TakeMove::RejectUpload,
};

std::string_view to_string(TakeMove m);
// The status after `m`, or nullopt when `m` is not allowed from `from`.
std::optional<TakeStatus> next_status(TakeStatus from, TakeMove m);

class TakeMoveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TakeTimings {
  std::int64_t take_start_ns = 0;
  std::optional<std::int64_t> take_end_ns;
  std::optional<double> take_duration_s;
  std::optional<double> processing_s;  // pipeline + emit
  std::optional<double> total_s;       // journal read to files queued
};

struct JournalSummary {
  std::size_t records_bytes = 0;  // intact prefix
  std::size_t file_bytes = 0;
  std::string tail_error;  // "" when intact
  std::string end;         // end record's reason, "none" without one
};

struct SectionRecord {
  double start = 0, end = 0;  // s since the first sample
  int degree = 0;
};

// The camera frames of a take (or of the daemon's run): every frame that
// came in (counted as it left the hand-off: tracked, overwritten or
// unconvertible), those given a pose, those whose tracking finished after the next
// frame was due (late), and those never tracked (dropped: overwritten in
// the hand-off to the tracker because it was busy, or lost by the camera
// driver).
struct FrameCounts {
  std::uint64_t frames = 0;
  std::uint64_t tracked = 0;
  std::uint64_t late = 0;
  std::uint64_t dropped = 0;
};

FrameCounts operator-(const FrameCounts& a, const FrameCounts& b);
nlohmann::json to_json(const FrameCounts& c);

struct TakeRecord {
  std::string id;
  TakeStatus status = TakeStatus::Recording;
  std::string created_utc;
  TakeTimings timings;
  // Set when the take ends.
  std::string end_reason;  // stop, cancel, long-press, end-of-stream, shutdown, recovered
  bool recovered = false;
  std::optional<std::size_t> samples_recorded;
  std::optional<std::size_t> samples_unwritten;  // the journal refused them (disk full)
  std::optional<std::size_t> marks;
  std::optional<FrameCounts> frames;  // during the take
  std::string recorded_utc;
  // Set by processing.
  std::optional<JournalSummary> journal;
  std::optional<std::size_t> samples;
  std::optional<std::size_t> samples_lost;  // recorded or unwritten, not in the journal
  std::optional<std::vector<SectionRecord>> sections;
  std::optional<std::size_t> keyframes;
  nlohmann::json metrics;  // the pipeline metrics; null until processed
  std::vector<std::string> files;
  std::vector<std::string> warnings;
  bool upload_disabled = false;  // "upload": "disabled"
  std::string processed_utc;
  std::string error;  // why processing failed
  // Set by uploads.
  std::map<std::string, std::string> uploaded;         // file -> sha256 acked
  std::map<std::string, std::string> upload_rejected;  // file -> server's reason
  std::string uploaded_utc;
};

nlohmann::json to_json(const TakeRecord& r);
// Reads what to_json writes; absent keys keep their defaults. Throws
// std::invalid_argument naming the key for a wrong type or unknown status.
TakeRecord take_record_from_json(const nlohmann::json& j);

}  // namespace wandrec::daemon
