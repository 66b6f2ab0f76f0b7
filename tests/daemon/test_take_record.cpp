// SPDX-License-Identifier: MIT
// Take life cycle: every (status, move) pair against the table of legal
// moves written out here, status names, and session.json round trips.
#include <gtest/gtest.h>

#include <set>
#include <tuple>

#include "daemon/take_record.hpp"

using namespace wandrec::daemon;
using S = TakeStatus;
using M = TakeMove;

namespace {
struct Legal {
  S from;
  M move;
  S to;
};

// The life cycle as docs/daemon.md draws it.
const std::vector<Legal> kLegal = {
    {S::Recording, M::Record, S::Recorded},
    {S::Recording, M::Cancel, S::Cancelled},
    {S::Recording, M::Recover, S::Recorded},
    {S::Processing, M::Interrupt, S::Recorded},
    {S::Recorded, M::StartProcessing, S::Processing},
    {S::Processing, M::Finish, S::Processed},
    {S::Processing, M::FinishIncomplete, S::Incomplete},
    {S::Incomplete, M::Ack, S::Incomplete},
    {S::Incomplete, M::AckLast, S::Incomplete},
    {S::Incomplete, M::RejectUpload, S::UploadFailed},
    {S::Processing, M::FindEmpty, S::Empty},
    {S::Processing, M::Fail, S::Failed},
    {S::Processing, M::Ack, S::Processing},
    {S::Processed, M::Ack, S::Processed},
    {S::UploadFailed, M::Ack, S::UploadFailed},
    {S::Processing, M::AckLast, S::Processing},
    {S::Processed, M::AckLast, S::Uploaded},
    {S::UploadFailed, M::AckLast, S::UploadFailed},
    {S::Processing, M::RejectUpload, S::UploadFailed},
    {S::Processed, M::RejectUpload, S::UploadFailed},
    {S::UploadFailed, M::RejectUpload, S::UploadFailed},
};
}  // namespace

TEST(TakeLifeCycle, EveryLegalMoveLeadsWhereTheTableSays) {
  for (const auto& l : kLegal) {
    const auto next = next_status(l.from, l.move);
    ASSERT_TRUE(next) << to_string(l.from) << " / " << to_string(l.move);
    EXPECT_EQ(*next, l.to) << to_string(l.from) << " / " << to_string(l.move);
  }
}

TEST(TakeLifeCycle, EveryOtherMoveIsRefused) {
  std::set<std::pair<S, M>> legal;
  for (const auto& l : kLegal) legal.insert({l.from, l.move});
  int refused = 0;
  for (const S s : kAllTakeStatuses) {
    for (const M m : kAllTakeMoves) {
      if (legal.count({s, m})) continue;
      EXPECT_FALSE(next_status(s, m))
          << to_string(s) << " / " << to_string(m) << " -> " << to_string(*next_status(s, m));
      ++refused;
    }
  }
  EXPECT_EQ(refused, 10 * 12 - 21);
  // Nothing ever goes back to recording, and settled takes stay settled.
  for (const M m : kAllTakeMoves) {
    for (const S s : {S::Cancelled, S::Empty, S::Failed, S::Uploaded}) {
      EXPECT_FALSE(next_status(s, m)) << to_string(s) << " / " << to_string(m);
    }
    for (const S s : kAllTakeStatuses) {
      const auto n = next_status(s, m);
      if (n) {
        EXPECT_NE(*n, S::Recording);
      }
    }
  }
}

TEST(TakeLifeCycle, StatusNamesRoundTripAndAreTheFileSpelling) {
  const std::vector<std::string> names = {"recording",     "recorded",  "cancelled", "processing",
                                          "processed",     "empty",     "failed",    "uploaded",
                                          "upload-failed", "incomplete"};
  ASSERT_EQ(std::size(kAllTakeStatuses), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(to_string(kAllTakeStatuses[i]), names[i]);
    EXPECT_EQ(take_status_from_string(names[i]), kAllTakeStatuses[i]);
  }
  EXPECT_FALSE(take_status_from_string("uploading"));
  EXPECT_FALSE(take_status_from_string(""));
}

TEST(TakeRecordJson, RoundTripKeepsEveryField) {
  TakeRecord r;
  r.id = "20261212-044512-3fa2";
  r.status = S::UploadFailed;
  r.created_utc = "2026-12-12T04:45:12.123Z";
  r.timings = {1'000'000'000, 3'500'000'000, 2.5, 0.25, 0.5};
  r.end_reason = "long-press";
  r.recovered = true;
  r.samples_recorded = 75;
  r.samples_unwritten = 3;
  r.marks = 2;
  r.frames = FrameCounts{95, 80, 4, 11};
  r.recorded_utc = "2026-12-12T04:45:15.000Z";
  r.journal = JournalSummary{4096, 4100, "byte 4096: bad checksum", "none"};
  r.samples = 74;
  r.samples_lost = 4;
  r.sections = std::vector<SectionRecord>{{0.5, 1.75, 5}};
  r.keyframes = 9;
  r.metrics = {{"kept_points", 70}};
  r.files = {"take.mrs", "take.gltf"};
  r.warnings = {"w1"};
  r.processed_utc = "2026-12-12T04:45:16.000Z";
  r.uploaded = {{"take.mrs", "ab12"}};
  r.upload_rejected = {{"take.gltf", "invalid: bad"}};
  const nlohmann::json j = to_json(r);
  EXPECT_EQ(j["status"], "upload-failed");
  EXPECT_EQ(j["timings"]["take_duration_s"], 2.5);
  EXPECT_EQ(j["journal"]["records_bytes"], 4096);
  EXPECT_EQ(j["sections"][0]["degree"], 5);
  const TakeRecord b = take_record_from_json(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(to_json(b), j);
  EXPECT_EQ(b.timings.take_end_ns, 3'500'000'000);
  EXPECT_EQ(b.upload_rejected.at("take.gltf"), "invalid: bad");
  EXPECT_TRUE(b.recovered);
  EXPECT_EQ(j["samples_unwritten"], 3);
  EXPECT_EQ(b.samples_lost, 4u);
  EXPECT_EQ(j["frames"],
            nlohmann::json({{"frames", 95}, {"tracked", 80}, {"late", 4}, {"dropped", 11}}));
  ASSERT_TRUE(b.frames.has_value());
  EXPECT_EQ(b.frames->dropped, 11u);
  // The counts of a take: the difference of the counters at its end and start.
  const FrameCounts d = FrameCounts{100, 90, 7, 12} - FrameCounts{60, 55, 2, 12};
  EXPECT_EQ(to_json(d),
            nlohmann::json({{"frames", 40}, {"tracked", 35}, {"late", 5}, {"dropped", 0}}));
}

TEST(TakeRecordJson, ReadsAFileWrittenBeforeTheRecordWasTyped) {
  // session.json as the recorder and the processing wrote it, keys in
  // their own order, "upload": "disabled", no uploads.
  const auto j = nlohmann::json::parse(R"({
    "id": "20260101-000000-abcd", "status": "processed", "created_utc": "x",
    "timings": {"take_start_ns": 5, "take_end_ns": 2000000005, "take_duration_s": 2.0,
                "processing_s": 0.1, "total_s": 0.2},
    "end_reason": "stop", "samples_recorded": 60, "marks": 0, "recorded_utc": "y",
    "journal": {"records_bytes": 10, "file_bytes": 10, "tail_error": "", "end": "stop"},
    "samples": 60, "sections": [], "keyframes": 7, "metrics": {"keyframes": 7},
    "files": ["take.mrs"], "warnings": [], "processed_utc": "z", "upload": "disabled"})");
  const TakeRecord r = take_record_from_json(j);
  EXPECT_EQ(r.status, S::Processed);
  EXPECT_EQ(r.samples, 60u);
  EXPECT_EQ(r.keyframes, 7u);
  EXPECT_TRUE(r.upload_disabled);
  EXPECT_EQ(r.timings.take_end_ns, 2000000005);
  ASSERT_TRUE(r.sections);
  EXPECT_TRUE(r.sections->empty());
  EXPECT_EQ(to_json(r), j);
}

TEST(TakeRecordJson, BadFieldsAreNamed) {
  try {
    take_record_from_json({{"status", "uploading"}});
    FAIL() << "unknown status accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown status \"uploading\""), std::string::npos);
  }
  try {
    take_record_from_json({{"status", "recorded"}, {"samples", "many"}});
    FAIL() << "string sample count accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"samples\""), std::string::npos) << e.what();
  }
  EXPECT_THROW(take_record_from_json(nlohmann::json::array()), std::invalid_argument);
}
