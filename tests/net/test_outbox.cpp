// SPDX-License-Identifier: MIT
// The on-disk outbox: jobs persist across re-opening, leave only through
// complete()/fail(), and crash leftovers are ignored.
#include <gtest/gtest.h>

#include "daemon/net/outbox.hpp"
#include "daemon/net/protocol.hpp"
#include "net_test_util.hpp"

namespace wandrec::net {
namespace {
using test::read_file;
using test::TempDir;

TEST(Outbox, JobsSurviveReopeningInOrder) {
  TempDir tmp("outbox");
  const auto src = tmp.path / "src";
  std::filesystem::create_directories(src);
  test::write_file(src / "take.mrs", "script one");
  test::write_file(src / "take.json", test::pattern(5000, 1));
  {
    Outbox box(tmp.path / "outbox");
    box.enqueue("S1", src / "take.mrs");
    box.enqueue("S1", src / "take.json");
    box.enqueue_content("S2", "take.mrs", "script two");
  }
  // The sources may go away: the outbox holds copies.
  std::filesystem::remove_all(src);
  Outbox box(tmp.path / "outbox");
  const auto jobs = box.pending();
  ASSERT_EQ(jobs.size(), 3u);
  EXPECT_EQ(jobs[0].session_id, "S1");
  EXPECT_EQ(jobs[0].name, "take.mrs");
  EXPECT_EQ(Outbox::read(jobs[0]), "script one");
  EXPECT_EQ(jobs[1].name, "take.json");
  EXPECT_EQ(jobs[1].size, 5000u);
  EXPECT_EQ(Outbox::read(jobs[1]), test::pattern(5000, 1));
  EXPECT_EQ(jobs[2].session_id, "S2");
  EXPECT_LT(jobs[0].seq, jobs[1].seq);
  EXPECT_LT(jobs[1].seq, jobs[2].seq);
  // A job enqueued after re-opening sorts after the old ones.
  const Job later = box.enqueue_content("S3", "x.txt", "x");
  EXPECT_GT(later.seq, jobs[2].seq);
}

TEST(Outbox, OnlyCompleteRemovesAJob) {
  TempDir tmp("outbox");
  Outbox box(tmp.path);
  const Job a = box.enqueue_content("S", "a.txt", "A");
  const Job b = box.enqueue_content("S", "b.txt", "B");
  EXPECT_EQ(box.pending_count(), 2u);
  box.complete(a);
  box.complete(a);  // no-op the second time
  Outbox again(tmp.path);
  const auto jobs = again.pending();
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].name, "b.txt");
  EXPECT_EQ(jobs[0].path, b.path);
}

TEST(Outbox, ReEnqueueReplacesThePendingJobForTheSameFile) {
  TempDir tmp("outbox");
  Outbox box(tmp.path);
  box.enqueue_content("S", "a.txt", "old");
  box.enqueue_content("S", "b.txt", "other");
  box.enqueue_content("S", "a.txt", "new");
  const auto jobs = box.pending();
  ASSERT_EQ(jobs.size(), 2u);
  EXPECT_EQ(jobs[0].name, "b.txt");
  EXPECT_EQ(jobs[1].name, "a.txt");
  EXPECT_EQ(Outbox::read(jobs[1]), "new");
}

TEST(Outbox, CrashLeftoversAndForeignFilesAreIgnored) {
  TempDir tmp("outbox");
  {
    Outbox box(tmp.path);
    box.enqueue_content("S", "a.txt", "A");
  }
  // What write_file_atomic leaves when killed before its rename, and junk.
  test::write_file(tmp.path / ".0000000000000007+S+b.txt.tmp-Ab12Cd", "half");
  test::write_file(tmp.path / "notes.txt", "not a job");
  test::write_file(tmp.path / "0000000000000009+S+..", "bad name");
  Outbox box(tmp.path);
  const auto jobs = box.pending();
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].name, "a.txt");
  EXPECT_FALSE(std::filesystem::exists(tmp.path / ".0000000000000007+S+b.txt.tmp-Ab12Cd"));
  EXPECT_TRUE(std::filesystem::exists(tmp.path / "notes.txt"));  // not ours: left alone
}

TEST(Outbox, BadNamesAreRefusedAndNothingIsWritten) {
  TempDir tmp("outbox");
  Outbox box(tmp.path);
  EXPECT_THROW(box.enqueue_content("../S", "a.txt", "A"), std::invalid_argument);
  EXPECT_THROW(box.enqueue_content("S", "../a.txt", "A"), std::invalid_argument);
  EXPECT_THROW(box.enqueue_content("S", "a+b.txt", "A"), std::invalid_argument);
  EXPECT_THROW(box.enqueue("S", tmp.path / "missing.txt"), std::runtime_error);
  EXPECT_EQ(box.pending_count(), 0u);
  EXPECT_EQ(test::count_files(tmp.path), 0u);
}

TEST(Outbox, FailMovesTheJobAsideWithItsReason) {
  TempDir tmp("outbox");
  Outbox box(tmp.path);
  const Job a = box.enqueue_content("S", "a.txt", "A");
  box.fail(a, "conflict: already stored");
  EXPECT_EQ(box.pending_count(), 0u);
  Outbox again(tmp.path);
  const auto failed = again.failed();
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].name, "a.txt");
  EXPECT_EQ(Outbox::read(failed[0]), "A");
  EXPECT_EQ(read_file(tmp.path / "failed" / ("reason+" + a.path.filename().string())),
            "conflict: already stored\n");
  EXPECT_EQ(again.failed_reason(failed[0]), "conflict: already stored");
  // A job in failed/ whose reason file is gone (a crash between the two).
  std::filesystem::remove(tmp.path / "failed" / ("reason+" + a.path.filename().string()));
  EXPECT_EQ(again.failed_reason(failed[0]), "moved to outbox/failed/ (no reason kept)");
}

TEST(Outbox, OneFlippedBitInAQueuedJobIsFoundOnRead) {
  TempDir tmp("outbox");
  Outbox box(tmp.path);
  const std::string content = test::pattern(4000, 5);
  const Job j = box.enqueue_content("S", "take.mrs", content);
  EXPECT_EQ(Outbox::read(j), content);
  std::string file = read_file(j.path);
  ASSERT_EQ(file.size(), content.size() + 89);  // the header line, then the content
  file[89 + 1234] = static_cast<char>(file[89 + 1234] ^ 0x10);
  test::write_file(j.path, file);
  try {
    Outbox::read(j);
    FAIL() << "a corrupted job was read as good";
  } catch (const CorruptJob& e) {
    EXPECT_NE(std::string(e.what()).find(to_hex(sha256(content))), std::string::npos) << e.what();
  }
  // A damaged header is corrupt too.
  file[3] = 'X';
  test::write_file(j.path, file);
  EXPECT_THROW(Outbox::read(j), CorruptJob);
  EXPECT_EQ(box.pending().at(0).size, content.size());
}

TEST(Outbox, AJobWithoutAStoredHashIsHashedOnOpeningAndSent) {
  TempDir tmp("outbox");
  const std::string content = "mrscript 1\nmethod m {\n}\n" + test::pattern(300, 7);
  {
    Outbox box(tmp.path);
    box.enqueue_content("S", "first.json", "{}");
  }
  // A job file as written without hashes: the bare content, next sequence number.
  const std::filesystem::path legacy = tmp.path / "0000000000000005+S+take.mrs";
  test::write_file(legacy, content);
  Outbox box(tmp.path);
  const auto jobs = box.pending();
  ASSERT_EQ(jobs.size(), 2u);
  EXPECT_EQ(jobs[1].path, legacy);
  EXPECT_EQ(jobs[1].size, content.size());
  EXPECT_EQ(Outbox::read(jobs[1]), content);
  EXPECT_EQ(read_file(legacy).substr(0, 89),
            "wandrec-outbox 1 sha256 " + to_hex(sha256(content)) + "\n");
  EXPECT_TRUE(box.failed().empty());
  // Opening again leaves it as it is; the next job comes after it.
  Outbox again(tmp.path);
  EXPECT_EQ(read_file(legacy).size(), content.size() + 89);
  EXPECT_EQ(again.enqueue_content("S", "x.json", "[]").seq, 6u);
}

TEST(Outbox, ADamagedHeaderIsNotTakenForAMissingOne) {
  TempDir tmp("outbox");
  Job j;
  {
    Outbox box(tmp.path);
    j = box.enqueue_content("S", "take.mrs", "content");
  }
  std::string file = read_file(j.path);
  file[2] = 'X';  // three bytes of the magic damaged
  file[9] = 'X';
  file[20] = 'X';
  test::write_file(j.path, file);
  Outbox box(tmp.path);
  EXPECT_EQ(read_file(j.path), file);  // not given a second header
  EXPECT_THROW(Outbox::read(box.pending().at(0)), CorruptJob);
}

}  // namespace
}  // namespace wandrec::net
