// Session directories: unique ids valid for the upload protocol, atomic
// merges of session.json, listing order, crash leftovers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <regex>
#include <set>

#include "daemon/session_store.hpp"

using namespace wandrec::daemon;
namespace fs = std::filesystem;

TEST(SessionStore, CreateUpdateList) {
  const fs::path spool =
      fs::path(WANDREC_BINARY_DIR) / "test-tmp" / ("store-" + std::to_string(::getpid()));
  fs::remove_all(spool);
  SessionStore store(spool);
  std::set<std::string> ids;
  for (int i = 0; i < 20; ++i) ids.insert(store.create({{"n", i}}));
  EXPECT_EQ(ids.size(), 20u);
  for (const auto& id : ids) {
    EXPECT_TRUE(std::regex_match(id, std::regex("[0-9]{8}-[0-9]{6}-[0-9a-f]{4}"))) << id;
  }
  const std::string id = *ids.begin();
  EXPECT_EQ(store.read(id)->value("status", ""), "recording");
  const auto j = store.update(id, {{"status", "processed"}, {"keyframes", 12}});
  EXPECT_EQ(j.value("n", -1), store.read(id)->value("n", -2));
  EXPECT_EQ(store.read(id)->value("keyframes", 0), 12);
  EXPECT_EQ(store.read(id)->value("status", ""), "processed");
  // A crash between mkdir and session.json: the journal alone marks it.
  fs::create_directories(spool / "sessions/00000000-000000-0000");
  std::ofstream(spool / "sessions/00000000-000000-0000/journal.wjl") << "x";
  fs::create_directories(spool / "sessions/00000000-000000-0001");  // empty: ignored
  const auto list = store.list();
  ASSERT_EQ(list.size(), 21u);
  EXPECT_EQ(list.front().id, "00000000-000000-0000");
  EXPECT_EQ(list.front().status, "recording");
  for (std::size_t i = 1; i < list.size(); ++i) EXPECT_LT(list[i - 1].id, list[i].id);
  EXPECT_FALSE(fs::exists(spool / "sessions" / id / "session.json.tmp"));
}
