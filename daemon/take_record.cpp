// SPDX-License-Identifier: MIT
#include "daemon/take_record.hpp"

#include <algorithm>

namespace wandrec::daemon {
namespace {
struct StatusName {
  TakeStatus status;
  std::string_view name;
};
constexpr StatusName kStatusNames[] = {
    {TakeStatus::Recording, "recording"},
    {TakeStatus::Recorded, "recorded"},
    {TakeStatus::Cancelled, "cancelled"},
    {TakeStatus::Processing, "processing"},
    {TakeStatus::Processed, "processed"},
    {TakeStatus::Empty, "empty"},
    {TakeStatus::Failed, "failed"},
    {TakeStatus::Uploaded, "uploaded"},
    {TakeStatus::UploadFailed, "upload-failed"},
    {TakeStatus::Incomplete, "incomplete"},
};

// Reads j[key] into v when present; a wrong type names the key.
template <class T>
void read_key(const nlohmann::json& j, const char* key, T& v) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return;
  try {
    v = it->get<T>();
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("session.json: \"") + key + "\": " + e.what());
  }
}

template <class T>
void read_key(const nlohmann::json& j, const char* key, std::optional<T>& v) {
  if (!j.contains(key) || j[key].is_null()) return;
  T x{};
  read_key(j, key, x);
  v = x;
}

template <class T>
void write_key(nlohmann::json& j, const char* key, const std::optional<T>& v) {
  if (v) j[key] = *v;
}

void write_key(nlohmann::json& j, const char* key, const std::string& v) {
  if (!v.empty()) j[key] = v;
}

nlohmann::json timings_json(const TakeTimings& t) {
  nlohmann::json j{{"take_start_ns", t.take_start_ns}};
  write_key(j, "take_end_ns", t.take_end_ns);
  write_key(j, "take_duration_s", t.take_duration_s);
  write_key(j, "processing_s", t.processing_s);
  write_key(j, "total_s", t.total_s);
  return j;
}

TakeTimings timings_from(const nlohmann::json& j) {
  TakeTimings t;
  read_key(j, "take_start_ns", t.take_start_ns);
  read_key(j, "take_end_ns", t.take_end_ns);
  read_key(j, "take_duration_s", t.take_duration_s);
  read_key(j, "processing_s", t.processing_s);
  read_key(j, "total_s", t.total_s);
  return t;
}

JournalSummary journal_from(const nlohmann::json& j) {
  JournalSummary s;
  read_key(j, "records_bytes", s.records_bytes);
  read_key(j, "file_bytes", s.file_bytes);
  read_key(j, "tail_error", s.tail_error);
  read_key(j, "end", s.end);
  return s;
}

std::vector<SectionRecord> sections_from(const nlohmann::json& j) {
  if (!j.is_array()) throw std::invalid_argument("session.json: \"sections\" is not an array");
  std::vector<SectionRecord> out;
  for (const auto& e : j) {
    SectionRecord s;
    read_key(e, "start", s.start);
    read_key(e, "end", s.end);
    read_key(e, "degree", s.degree);
    out.push_back(s);
  }
  return out;
}
}  // namespace

std::string_view to_string(TakeStatus s) {
  for (const auto& n : kStatusNames) {
    if (n.status == s) return n.name;
  }
  return "unknown";
}

std::optional<TakeStatus> take_status_from_string(std::string_view s) {
  for (const auto& n : kStatusNames) {
    if (n.name == s) return n.status;
  }
  return std::nullopt;
}

bool awaits_processing(TakeStatus s) {
  return s == TakeStatus::Recording || s == TakeStatus::Recorded || s == TakeStatus::Processing;
}

std::string_view to_string(TakeMove m) {
  switch (m) {
    case TakeMove::Record: return "record";
    case TakeMove::Cancel: return "cancel";
    case TakeMove::Recover: return "recover";
    case TakeMove::Interrupt: return "interrupt";
    case TakeMove::StartProcessing: return "start processing";
    case TakeMove::Finish: return "finish processing";
    case TakeMove::FinishIncomplete: return "finish processing incomplete";
    case TakeMove::FindEmpty: return "find empty";
    case TakeMove::Fail: return "fail";
    case TakeMove::Ack: return "ack";
    case TakeMove::AckLast: return "ack last file";
    case TakeMove::RejectUpload: return "reject upload";
  }
  return "unknown";
}

std::optional<TakeStatus> next_status(TakeStatus from, TakeMove m) {
  using S = TakeStatus;
  const bool uploading = from == S::Processing || from == S::Processed || from == S::Incomplete ||
                         from == S::UploadFailed;
  switch (m) {
    case TakeMove::Record:
    case TakeMove::Recover:
      if (from == S::Recording) return S::Recorded;
      break;
    case TakeMove::Cancel:
      if (from == S::Recording) return S::Cancelled;
      break;
    case TakeMove::Interrupt:
      if (from == S::Processing) return S::Recorded;
      break;
    case TakeMove::StartProcessing:
      if (from == S::Recorded) return S::Processing;
      break;
    case TakeMove::Finish:
      if (from == S::Processing) return S::Processed;
      break;
    case TakeMove::FinishIncomplete:
      if (from == S::Processing) return S::Incomplete;
      break;
    case TakeMove::FindEmpty:
      if (from == S::Processing) return S::Empty;
      break;
    case TakeMove::Fail:
      if (from == S::Processing) return S::Failed;
      break;
    case TakeMove::Ack:
      if (uploading) return from;
      break;
    case TakeMove::AckLast:
      if (from == S::Processed) return S::Uploaded;
      if (uploading) return from;
      break;
    case TakeMove::RejectUpload:
      if (uploading) return S::UploadFailed;
      break;
  }
  return std::nullopt;
}

FrameCounts operator-(const FrameCounts& a, const FrameCounts& b) {
  auto d = [](std::uint64_t x, std::uint64_t y) { return x > y ? x - y : 0; };
  return {d(a.frames, b.frames), d(a.tracked, b.tracked), d(a.late, b.late),
          d(a.dropped, b.dropped)};
}

nlohmann::json to_json(const FrameCounts& c) {
  return {{"frames", c.frames}, {"tracked", c.tracked}, {"late", c.late}, {"dropped", c.dropped}};
}

nlohmann::json to_json(const TakeRecord& r) {
  nlohmann::json j;
  j["id"] = r.id;
  j["status"] = std::string(to_string(r.status));
  write_key(j, "created_utc", r.created_utc);
  j["timings"] = timings_json(r.timings);
  write_key(j, "end_reason", r.end_reason);
  if (r.recovered) j["recovered"] = true;
  write_key(j, "samples_recorded", r.samples_recorded);
  write_key(j, "samples_unwritten", r.samples_unwritten);
  write_key(j, "marks", r.marks);
  if (r.frames) j["frames"] = to_json(*r.frames);
  write_key(j, "recorded_utc", r.recorded_utc);
  if (r.journal) {
    j["journal"] = {{"records_bytes", r.journal->records_bytes},
                    {"file_bytes", r.journal->file_bytes},
                    {"tail_error", r.journal->tail_error},
                    {"end", r.journal->end}};
  }
  write_key(j, "samples", r.samples);
  write_key(j, "samples_lost", r.samples_lost);
  if (r.sections) {
    j["sections"] = nlohmann::json::array();
    for (const auto& s : *r.sections) {
      j["sections"].push_back({{"start", s.start}, {"end", s.end}, {"degree", s.degree}});
    }
  }
  write_key(j, "keyframes", r.keyframes);
  if (!r.metrics.is_null()) j["metrics"] = r.metrics;
  if (r.keyframes) {  // the pipeline ran
    j["files"] = r.files;
    j["warnings"] = r.warnings;
  }
  if (r.upload_disabled) j["upload"] = "disabled";
  write_key(j, "processed_utc", r.processed_utc);
  write_key(j, "error", r.error);
  if (!r.uploaded.empty()) j["uploaded"] = r.uploaded;
  if (!r.upload_rejected.empty()) j["upload_rejected"] = r.upload_rejected;
  write_key(j, "uploaded_utc", r.uploaded_utc);
  return j;
}

TakeRecord take_record_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw std::invalid_argument("session.json: not a JSON object");
  TakeRecord r;
  read_key(j, "id", r.id);
  std::string status = "recording";
  read_key(j, "status", status);
  const auto s = take_status_from_string(status);
  if (!s) throw std::invalid_argument("session.json: unknown status \"" + status + "\"");
  r.status = *s;
  read_key(j, "created_utc", r.created_utc);
  if (j.contains("timings")) r.timings = timings_from(j["timings"]);
  read_key(j, "end_reason", r.end_reason);
  read_key(j, "recovered", r.recovered);
  read_key(j, "samples_recorded", r.samples_recorded);
  read_key(j, "samples_unwritten", r.samples_unwritten);
  read_key(j, "marks", r.marks);
  if (j.contains("frames")) {
    const nlohmann::json& f = j["frames"];
    if (!f.is_object()) throw std::invalid_argument("session.json: frames: not an object");
    FrameCounts c;
    read_key(f, "frames", c.frames);
    read_key(f, "tracked", c.tracked);
    read_key(f, "late", c.late);
    read_key(f, "dropped", c.dropped);
    r.frames = c;
  }
  read_key(j, "recorded_utc", r.recorded_utc);
  if (j.contains("journal")) r.journal = journal_from(j["journal"]);
  read_key(j, "samples", r.samples);
  read_key(j, "samples_lost", r.samples_lost);
  if (j.contains("sections")) r.sections = sections_from(j["sections"]);
  read_key(j, "keyframes", r.keyframes);
  if (j.contains("metrics")) r.metrics = j["metrics"];
  read_key(j, "files", r.files);
  read_key(j, "warnings", r.warnings);
  std::string upload;
  read_key(j, "upload", upload);
  r.upload_disabled = upload == "disabled";
  read_key(j, "processed_utc", r.processed_utc);
  read_key(j, "error", r.error);
  read_key(j, "uploaded", r.uploaded);
  read_key(j, "upload_rejected", r.upload_rejected);
  read_key(j, "uploaded_utc", r.uploaded_utc);
  return r;
}

}  // namespace wandrec::daemon
