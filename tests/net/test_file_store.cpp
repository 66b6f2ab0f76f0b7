// SPDX-License-Identifier: MIT
// The receiver's store: atomic, idempotent by client + session id + name,
// never overwriting, validator before storing, no symbolic links followed,
// modes from the umask, crash leftovers removed; errors become replies.
#include <gtest/gtest.h>
#include <sys/stat.h>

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
  auto r1 = store.put("w", make_upload("S1", "take.mrs", content));
  ASSERT_TRUE(std::holds_alternative<Ack>(r1));
  EXPECT_EQ(std::get<Ack>(r1).status, AckStatus::Stored);
  EXPECT_EQ(std::get<Ack>(r1).sha256, sha256(content));
  EXPECT_EQ(read_file(tmp.path / "in" / "w" / "S1" / "take.mrs"), content);
  auto r2 = store.put("w", make_upload("S1", "take.mrs", content));
  ASSERT_TRUE(std::holds_alternative<Ack>(r2));
  EXPECT_EQ(std::get<Ack>(r2).status, AckStatus::AlreadyStored);
  EXPECT_EQ(test::count_files(tmp.path / "in"), 1u);
}

TEST(FileStore, DifferentContentForAStoredNameIsAConflict) {
  TempDir tmp("store");
  FileStore store(tmp.path);
  store.put("w", make_upload("S", "a.txt", "first"));
  auto r = store.put("w", make_upload("S", "a.txt", "second"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r));
  EXPECT_EQ(std::get<ErrorReply>(r).code, ErrorCode::Conflict);
  EXPECT_EQ(std::get<ErrorReply>(r).name, "a.txt");
  EXPECT_EQ(read_file(tmp.path / "w" / "S" / "a.txt"), "first");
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
  auto r = store.put("w", make_upload("S", "take.mrs", "a bad script"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r));
  EXPECT_EQ(std::get<ErrorReply>(r).code, ErrorCode::ValidationFailed);
  EXPECT_EQ(std::get<ErrorReply>(r).message, "take.mrs:1:3: bad statement");
  auto t = store.put("w", make_upload("S", "boom.mrs", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(t));
  EXPECT_EQ(std::get<ErrorReply>(t).code, ErrorCode::ValidationFailed);
  EXPECT_NE(std::get<ErrorReply>(t).message.find("parser exploded"), std::string::npos);
  EXPECT_EQ(test::count_files(tmp.path), 0u);
  EXPECT_TRUE(
      std::holds_alternative<Ack>(store.put("w", make_upload("S", "take.txt", "a bad day"))));
}

TEST(FileStore, BadNamesAndHashesNeverTouchTheDisk) {
  TempDir tmp("store");
  FileStore store(tmp.path / "in");
  auto r1 = store.put("w", make_upload("S", "../escape.txt", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r1));
  EXPECT_EQ(std::get<ErrorReply>(r1).code, ErrorCode::BadName);
  auto r2 = store.put("w", make_upload("..", "a.txt", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r2));
  EXPECT_EQ(std::get<ErrorReply>(r2).code, ErrorCode::BadSessionId);
  Upload u = make_upload("S", "a.txt", "x");
  u.payload = "y";
  auto r3 = store.put("w", u);
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r3));
  EXPECT_EQ(std::get<ErrorReply>(r3).code, ErrorCode::HashMismatch);
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "escape.txt"));
  EXPECT_EQ(test::count_files(tmp.path), 0u);
}

TEST(FileStore, AnUnwritableSessionDirectoryIsARetryableStorageFailure) {
  TempDir tmp("store");
  FileStore store(tmp.path);
  std::filesystem::create_directories(tmp.path / "w");
  test::write_file(tmp.path / "w" / "S", "a file where the session directory should be");
  auto r = store.put("w", make_upload("S", "a.txt", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r));
  EXPECT_EQ(std::get<ErrorReply>(r).code, ErrorCode::StorageFailed);
  EXPECT_TRUE(is_retryable(std::get<ErrorReply>(r).code));
}

TEST(FileStore, EachClientHasItsOwnDirectory) {
  TempDir tmp("store");
  FileStore store(tmp.path);
  auto a = store.put("wand-a", make_upload("S", "take.mrs", "from a"));
  auto b = store.put("wand-b", make_upload("S", "take.mrs", "from b"));
  ASSERT_TRUE(std::holds_alternative<Ack>(a));
  ASSERT_TRUE(std::holds_alternative<Ack>(b));
  EXPECT_EQ(std::get<Ack>(b).status, AckStatus::Stored);
  EXPECT_EQ(read_file(tmp.path / "wand-a" / "S" / "take.mrs"), "from a");
  EXPECT_EQ(read_file(tmp.path / "wand-b" / "S" / "take.mrs"), "from b");
  // A client name that could leave the directory is refused.
  auto bad = store.put("..", make_upload("S", "x.txt", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(bad));
  EXPECT_EQ(test::count_files(tmp.path), 2u);
}

TEST(FileStore, TemporaryFilesOfAKilledReceiverAreRemovedAtStart) {
  TempDir tmp("store");
  std::filesystem::create_directories(tmp.path / ".incoming");
  test::write_file(tmp.path / ".incoming" / "4242-0", "half an upload");
  test::write_file(tmp.path / ".incoming" / "4242-1", "another half");
  FileStore store(tmp.path);
  EXPECT_TRUE(std::filesystem::is_empty(tmp.path / ".incoming"));
  // An upload that is begun and dropped leaves nothing either.
  {
    auto b = store.begin("w", "S", "a.txt");
    ASSERT_TRUE(std::holds_alternative<std::unique_ptr<FileStore::Incoming>>(b));
    std::get<std::unique_ptr<FileStore::Incoming>>(b)->write("part");
    EXPECT_EQ(test::count_files(tmp.path), 1u);
  }
  EXPECT_EQ(test::count_files(tmp.path), 0u);
}

TEST(FileStore, SymbolicLinksInsideTheDirectoryAreNotFollowed) {
  TempDir tmp("store");
  const auto outside = tmp.path / "outside";
  std::filesystem::create_directories(outside);
  test::write_file(outside / "victim.txt", "precious");
  const auto dir = tmp.path / "in";
  FileStore store(dir);
  std::filesystem::create_directories(dir / "w" / "S2");
  std::filesystem::create_directory_symlink(outside, dir / "w" / "S1");
  std::filesystem::create_symlink(outside / "victim.txt", dir / "w" / "S2" / "victim.txt");

  auto r1 = store.put("w", make_upload("S1", "planted.txt", "x"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r1));
  EXPECT_EQ(std::get<ErrorReply>(r1).code, ErrorCode::StorageFailed);
  EXPECT_NE(std::get<ErrorReply>(r1).message.find("symbolic links are not followed"),
            std::string::npos)
      << std::get<ErrorReply>(r1).message;
  auto r2 = store.put("w", make_upload("S2", "victim.txt", "overwritten"));
  ASSERT_TRUE(std::holds_alternative<ErrorReply>(r2));
  EXPECT_EQ(std::get<ErrorReply>(r2).code, ErrorCode::StorageFailed);
  EXPECT_FALSE(std::filesystem::exists(outside / "planted.txt"));
  EXPECT_EQ(read_file(outside / "victim.txt"), "precious");
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "w" / "S2" / "victim.txt"));
}

TEST(FileStore, FilesAndDirectoriesHonourTheUmask) {
  TempDir tmp("store");
  const mode_t old = ::umask(027);
  FileStore store(tmp.path);
  auto r = store.put("w", make_upload("S", "take.mrs", "x"));
  ::umask(old);
  ASSERT_TRUE(std::holds_alternative<Ack>(r));
  using P = std::filesystem::perms;
  const auto mode = [](const std::filesystem::path& p) {
    return std::filesystem::status(p).permissions() & P::all;
  };
  EXPECT_EQ(mode(tmp.path / "w" / "S" / "take.mrs"),
            P::owner_read | P::owner_write | P::group_read);
  EXPECT_EQ(mode(tmp.path / "w" / "S"), P::owner_all | P::group_read | P::group_exec);
  EXPECT_EQ(mode(tmp.path / "w"), P::owner_all | P::group_read | P::group_exec);
}

}  // namespace
}  // namespace wandrec::net
