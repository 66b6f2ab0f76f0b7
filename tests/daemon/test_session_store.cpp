// SPDX-License-Identifier: MIT
// Session directories: unique ids valid for the upload protocol, the take
// moves through session.json (legal ones written, illegal ones refused and
// leaving the file as it was), listing order, crash leftovers.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <regex>
#include <set>

#include "daemon/session_store.hpp"

using namespace wandrec::daemon;
namespace fs = std::filesystem;

namespace {
fs::path fresh_spool(const std::string& name) {
  const fs::path spool = fs::path(WANDREC_BINARY_DIR) / "test-tmp" /
                         ("store-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(spool);
  return spool;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Expects `f` to throw TakeMoveError whose message names all of `words`.
template <class F>
void expect_refused(F f, const std::vector<std::string>& words) {
  try {
    f();
    ADD_FAILURE() << "move accepted";
  } catch (const TakeMoveError& e) {
    for (const auto& w : words) {
      EXPECT_NE(std::string(e.what()).find(w), std::string::npos) << e.what() << " lacks " << w;
    }
  }
}
}  // namespace

TEST(SessionStore, CreateAndList) {
  const fs::path spool = fresh_spool("list");
  SessionStore store(spool);
  std::set<std::string> ids;
  for (int i = 0; i < 20; ++i) ids.insert(store.create(1000 + i));
  EXPECT_EQ(ids.size(), 20u);
  for (const auto& id : ids) {
    EXPECT_TRUE(std::regex_match(id, std::regex("[0-9]{8}-[0-9]{6}-[0-9a-f]{24}"))) << id;
  }
  const std::string id = *ids.begin();
  const auto r = store.read(id);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, TakeStatus::Recording);
  EXPECT_GE(r->timings.take_start_ns, 1000);
  EXPECT_FALSE(r->created_utc.empty());
  // A crash between mkdir and session.json: the journal alone marks it.
  fs::create_directories(spool / "sessions/00000000-000000-0000");
  std::ofstream(spool / "sessions/00000000-000000-0000/journal.wjl") << "x";
  fs::create_directories(spool / "sessions/00000000-000000-0001");  // empty: ignored
  const auto list = store.list();
  ASSERT_EQ(list.size(), 21u);
  EXPECT_EQ(list.front().id, "00000000-000000-0000");
  EXPECT_EQ(list.front().status, TakeStatus::Recording);
  for (std::size_t i = 1; i < list.size(); ++i) EXPECT_LT(list[i - 1].id, list[i].id);
  EXPECT_FALSE(fs::exists(spool / "sessions" / id / "session.json.tmp"));
  EXPECT_FALSE(store.read("00000000-000000-0001"));
}

TEST(SessionStore, ATakeWalksItsLifeCycle) {
  SessionStore store(fresh_spool("walk"));
  const std::string id = store.create(2'000'000'000);
  EXPECT_EQ(store.recorded(id, {"stop", 5'000'000'000, 90, 2}).status, TakeStatus::Recorded);
  auto r = *store.read(id);
  EXPECT_EQ(r.end_reason, "stop");
  EXPECT_EQ(r.samples_recorded, 90u);
  EXPECT_EQ(r.marks, 2u);
  EXPECT_DOUBLE_EQ(*r.timings.take_duration_s, 3.0);
  EXPECT_EQ(store.processing(id).status, TakeStatus::Processing);
  ProcessedTake p;
  p.samples = 88;
  p.keyframes = 11;
  p.files = {"take.mrs", "take.gltf"};
  p.sections = {{0.5, 2.0, 5}};
  p.processing_s = 0.25;
  EXPECT_EQ(store.processed(id, p).status, TakeStatus::Processed);
  EXPECT_EQ(store.acked(id, "take.mrs", "aa", false).status, TakeStatus::Processed);
  r = store.acked(id, "take.gltf", "bb", true);
  EXPECT_EQ(r.status, TakeStatus::Uploaded);
  EXPECT_EQ(r.uploaded.size(), 2u);
  EXPECT_EQ(r.uploaded.at("take.gltf"), "bb");
  EXPECT_FALSE(r.uploaded_utc.empty());
  r = *store.read(id);  // as written
  EXPECT_EQ(r.status, TakeStatus::Uploaded);
  EXPECT_EQ(r.keyframes, 11u);
  EXPECT_EQ(r.timings.take_start_ns, 2'000'000'000);  // kept through every move
  EXPECT_DOUBLE_EQ(*r.timings.processing_s, 0.25);
  ASSERT_TRUE(r.sections);
  EXPECT_EQ(r.sections->at(0).degree, 5);
}

TEST(SessionStore, RecoveryAndInterruptedProcessingGoBackToRecorded) {
  SessionStore store(fresh_spool("recover"));
  const std::string a = store.create(0);
  const auto r = store.recovered(a);
  EXPECT_EQ(r.status, TakeStatus::Recorded);
  EXPECT_TRUE(r.recovered);
  EXPECT_EQ(r.end_reason, "recovered");
  store.processing(a);
  EXPECT_EQ(store.interrupted(a).status, TakeStatus::Recorded);
  EXPECT_EQ(store.processing(a).status, TakeStatus::Processing);
  EXPECT_EQ(store.failed(a, "journal: bad header").status, TakeStatus::Failed);
  EXPECT_EQ(store.read(a)->error, "journal: bad header");
}

TEST(SessionStore, IllegalMovesAreRefusedAndChangeNothing) {
  SessionStore store(fresh_spool("refuse"));
  const std::string id = store.create(0);
  const fs::path file = store.dir(id) / "session.json";
  const std::string before = slurp(file);
  expect_refused([&] { store.processing(id); }, {id, "start processing", "recording"});
  expect_refused([&] { store.processed(id, {}); }, {id, "finish processing", "recording"});
  expect_refused([&] { store.acked(id, "take.mrs", "aa", true); }, {id, "ack", "recording"});
  expect_refused([&] { store.upload_failed(id, "f", "w"); }, {id, "reject upload"});
  expect_refused([&] { store.interrupted(id); }, {id, "interrupt", "recording"});
  expect_refused([&] { store.failed(id, "x"); }, {id, "fail", "recording"});
  EXPECT_EQ(slurp(file), before);

  store.cancelled(id, {"cancel", 10, 3, 0});
  expect_refused([&] { store.recorded(id, {"stop", 10, 3, 0}); }, {"record", "cancelled"});
  expect_refused([&] { store.recovered(id); }, {"recover", "cancelled"});
  expect_refused([&] { store.processing(id); }, {"start processing", "cancelled"});
  EXPECT_EQ(store.read(id)->status, TakeStatus::Cancelled);

  const std::string u = store.create(0);
  store.recorded(u, {"stop", 10, 3, 0});
  store.processing(u);
  store.processed(u, {});
  store.uploaded(u);
  expect_refused([&] { store.processing(u); }, {u, "start processing", "uploaded"});
  expect_refused([&] { store.upload_failed(u, "f", "w"); }, {"reject upload", "uploaded"});
  expect_refused([&] { store.acked(u, "f", "aa", false); }, {"ack", "uploaded"});
  EXPECT_EQ(store.read(u)->status, TakeStatus::Uploaded);
  EXPECT_THROW(store.recorded("20000101-000000-ffff", {}), std::runtime_error);
}

TEST(SessionStore, RejectedUploadIsKeptBesideLaterAcks) {
  SessionStore store(fresh_spool("reject"));
  const std::string id = store.create(0);
  store.recorded(id, {"stop", 10, 3, 0});
  store.processing(id);
  store.acked(id, "take.mrs", "aa", false);  // acked before the record said processed
  store.processed(id, {});
  auto r = store.upload_failed(id, "take.gltf", "invalid: bad accessor");
  EXPECT_EQ(r.status, TakeStatus::UploadFailed);
  r = store.acked(id, "take.json", "cc", true);
  EXPECT_EQ(r.status, TakeStatus::UploadFailed);
  EXPECT_EQ(r.uploaded.size(), 2u);
  EXPECT_EQ(r.upload_rejected.at("take.gltf"), "invalid: bad accessor");
}
