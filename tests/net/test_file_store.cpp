// SPDX-License-Identifier: MIT
// The receiver's store: atomic, idempotent by session id + name, never
// overwriting, validator before storing; errors become replies.
#include <gtest/gtest.h>

#include "daemon/net/file_store.hpp"
#include "net_test_util.hpp"

namespace wandrec::net {
namespace {
using test::read_file;
using test::TempDir;

TEST(FileStore, StoresOnceAndAcksAResendAsAlreadyStored) {
  TempDir tmp("store");
  FileStore store(tmp.path / "in");
  const std::string content = test::pattern(10000, 3);
  auto r1 = store.put(make_upload("S1", "take.mrs", content));
  ASSERT_TRUE(std::holds_alternative<Ack>(r1));
  EXPECT_EQ(std::get<Ack>(r1).status, AckStatus::Stored);
  EXPECT_EQ(std::get<Ack>(r1).sha256, sha256(content));
  EXPECT_EQ(read_file(tmp.path / "in" / "S1" / "take.mrs"), content);
  auto r2 = store.put(make_upload("S1", "take.mrs", content));
  ASSERT_TRUE(std::holds_alternative<Ack>(r2));
  EXPECT_EQ(std::get<Ack>(r2).status, AckStatus::AlreadyStored);
  EXPECT_EQ(test::count_files(tmp.path / "in"), 1u);
}

TEST(FileStore, DifferentContentForAStoredNameIsAConflict) {
  TempDir tmp("store");
  FileStore store(tmp.path);
  store.put(make_upload("S", "a.txt", "first"));
  auto r = store.put(make_upload("S", "a.txt", "second"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r));
  EXPECT_EQ(std::get<ErrorReply>(r).code, ErrorCode::Conflict);
  EXPECT_EQ(std::get<ErrorReply>(r).name, "a.txt");
  EXPECT_EQ(read_file(tmp.path / "S" / "a.txt"), "first");
}

TEST(FileStore, ValidatorRejectsBeforeAnythingIsStored) {
  TempDir tmp("store");
  FileStore store(
      tmp.path,
      [](const std::string& name, std::string_view content) -> std::optional<std::string> {
        if (name.ends_with(".mrs") && content.find("bad") != std::string_view::npos)
          return "take.mrs:1:3: bad statement";
        if (name == "boom.mrs") throw std::runtime_error("parser exploded");
        return std::nullopt;
      });
  auto r = store.put(make_upload("S", "take.mrs", "a bad script"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r));
  EXPECT_EQ(std::get<ErrorReply>(r).code, ErrorCode::ValidationFailed);
  EXPECT_EQ(std::get<ErrorReply>(r).message, "take.mrs:1:3: bad statement");
  auto t = store.put(make_upload("S", "boom.mrs", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(t));
  EXPECT_EQ(std::get<ErrorReply>(t).code, ErrorCode::ValidationFailed);
  EXPECT_NE(std::get<ErrorReply>(t).message.find("parser exploded"), std::string::npos);
  EXPECT_EQ(test::count_files(tmp.path), 0u);
  EXPECT_TRUE(std::holds_alternative<Ack>(store.put(make_upload("S", "take.txt", "a bad day"))));
}

TEST(FileStore, BadNamesAndHashesNeverTouchTheDisk) {
  TempDir tmp("store");
  FileStore store(tmp.path / "in");
  auto r1 = store.put(make_upload("S", "../escape.txt", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r1));
  EXPECT_EQ(std::get<ErrorReply>(r1).code, ErrorCode::BadName);
  auto r2 = store.put(make_upload("..", "a.txt", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r2));
  EXPECT_EQ(std::get<ErrorReply>(r2).code, ErrorCode::BadSessionId);
  Upload u = make_upload("S", "a.txt", "x");
  u.payload = "y";
  auto r3 = store.put(u);
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r3));
  EXPECT_EQ(std::get<ErrorReply>(r3).code, ErrorCode::HashMismatch);
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "escape.txt"));
  EXPECT_EQ(test::count_files(tmp.path), 0u);
}

TEST(FileStore, AnUnwritableSessionDirectoryIsARetryableStorageFailure) {
  TempDir tmp("store");
  FileStore store(tmp.path);
  test::write_file(tmp.path / "S", "a file where the session directory should be");
  auto r = store.put(make_upload("S", "a.txt", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r));
  EXPECT_EQ(std::get<ErrorReply>(r).code, ErrorCode::StorageFailed);
  EXPECT_TRUE(is_retryable(std::get<ErrorReply>(r).code));
}

}  // namespace
}  // namespace wandrec::net
