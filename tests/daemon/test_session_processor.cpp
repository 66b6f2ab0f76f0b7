// SPDX-License-Identifier: MIT
// A recorded take through process_session: the [emit] relative switch
// decides the emitted frame, the [emit] call settings reach the script, the take moves to processed
// with its numbers, a take that lost samples ends incomplete, a take killed before its journal is
// empty, a take the outbox refuses goes back to recorded, and a take that is not recorded is
// refused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <iterator>

#include "daemon/journal.hpp"
#include "daemon/net/outbox.hpp"
#include "daemon/session_processor.hpp"

using namespace wandrec::daemon;
namespace fs = std::filesystem;

namespace {
const Eigen::Vector3d kStart(100.0, 200.0, 300.0);  // world position of the first sample, mm

// A recorded take: 3 s at 30 Hz along x at 20 mm/s from kStart.
std::string record_take(SessionStore& store, std::size_t unwritten = 0) {
  const std::int64_t t0 = 5'000'000'000;
  const std::string id = store.create(t0);
  JournalWriter w(store.dir(id) / "journal.wjl", id, t0);
  std::size_t n = 0;
  for (int i = 0; i <= 90; ++i, ++n) {
    const double t = i / 30.0;
    w.append(JournalSample{t0 + static_cast<std::int64_t>(t * 1e9),
                           kStart + Eigen::Vector3d(20.0 * t, 0, 0),
                           Eigen::Quaterniond::Identity()});
  }
  w.append(JournalEnd{t0 + 3'100'000'000, "stop"});
  w.close();
  store.recorded(id, {"stop", t0 + 3'100'000'000, n, 0, unwritten});
  return id;
}

nlohmann::json emitted(const SessionStore& store, const std::string& id) {
  std::ifstream in(store.dir(id) / "out" / "take.json");
  return nlohmann::json::parse(in);
}

DaemonConfig config_with(bool relative, const fs::path& spool) {
  DaemonConfig c;
  c.spool_dir = spool;
  c.formats = {wandrec::emit::Format::Json};
  c.relative = relative;
  return c;
}

fs::path fresh_spool(const std::string& name) {
  const fs::path p = fs::path(WANDREC_BINARY_DIR) / "test-tmp" /
                     ("processor-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}
}  // namespace

TEST(SessionProcessor, EmitRelativeFalseWritesWorldPositions) {
  const fs::path spool = fresh_spool("world");
  SessionStore store(spool);
  const std::string id = record_take(store);
  const ProcessOutcome r = process_session(store, id, config_with(false, spool), nullptr, {});
  ASSERT_EQ(r.status, TakeStatus::Processed) << r.error;
  const nlohmann::json j = emitted(store, id);
  EXPECT_EQ(j["relative"], false);
  const auto& k0 = j["keyframes"].front()["p"];
  EXPECT_NEAR(k0[0].get<double>(), kStart.x(), 1e-6);
  EXPECT_NEAR(k0[1].get<double>(), kStart.y(), 1e-6);
  EXPECT_NEAR(k0[2].get<double>(), kStart.z(), 1e-6);
  const auto& kn = j["keyframes"].back()["p"];
  EXPECT_NEAR(kn[0].get<double>(), kStart.x() + 60.0, 0.5);
}

TEST(SessionProcessor, EmitRelativeTrueWritesPositionsFromTheStart) {
  const fs::path spool = fresh_spool("relative");
  SessionStore store(spool);
  const std::string id = record_take(store);
  const ProcessOutcome r = process_session(store, id, config_with(true, spool), nullptr, {});
  ASSERT_EQ(r.status, TakeStatus::Processed) << r.error;
  const nlohmann::json j = emitted(store, id);
  EXPECT_EQ(j["relative"], true);
  EXPECT_NEAR(j["origin"][0].get<double>(), kStart.x(), 1e-6);
  const auto& k0 = j["keyframes"].front()["p"];
  EXPECT_NEAR(k0[0].get<double>(), 0.0, 1e-6);
  EXPECT_NEAR(k0[2].get<double>(), 0.0, 1e-6);
  const auto& kn = j["keyframes"].back()["p"];
  EXPECT_NEAR(kn[0].get<double>(), 60.0, 0.5);
  // The record as written: 91 samples, keyframes, the file, no upload.
  const TakeRecord rec = *store.read(id);
  EXPECT_EQ(rec.status, TakeStatus::Processed);
  EXPECT_EQ(rec.samples, 91u);
  EXPECT_EQ(rec.keyframes, r.keyframes);
  EXPECT_GE(r.keyframes, 2u);
  EXPECT_EQ(rec.files, std::vector<std::string>{"take.json"});
  EXPECT_TRUE(rec.upload_disabled);
  EXPECT_TRUE(fs::exists(store.dir(id) / "samples.csv"));
}

TEST(SessionProcessor, EmitCallSettingsReachTheScript) {
  const fs::path spool = fresh_spool("call");
  SessionStore store(spool);
  const std::string id = record_take(store);
  DaemonConfig c = config_with(true, spool);
  c.formats = {wandrec::emit::Format::Mrs};
  c.playback = {12.5, 0.25, true};
  const ProcessOutcome r = process_session(store, id, c, nullptr, {});
  ASSERT_EQ(r.status, TakeStatus::Processed) << r.error;
  std::ifstream in(store.dir(id) / "out" / "take.mrs");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\n  call start 12.5 scale 0.25 repeat loop\n"), std::string::npos) << text;
}

// [emit] frame, gltf_sampling, gltf_mesh and bvh_rate reach the files as
// the same flags of `wandrec process` do.
TEST(SessionProcessor, EmitOutputChoicesReachTheFiles) {
  const fs::path spool = fresh_spool("choices");
  SessionStore store(spool);
  const std::string id = record_take(store);
  DaemonConfig c = config_with(true, spool);
  c.formats = {wandrec::emit::Format::Json, wandrec::emit::Format::Gltf,
               wandrec::emit::Format::Bvh};
  c.frame = wandrec::emit::Frame::World;
  c.gltf_sampling.rate_hz = 50.0;
  c.gltf_mesh = false;
  c.bvh_rate_hz = 20.0;
  const ProcessOutcome r = process_session(store, id, c, nullptr, {});
  ASSERT_EQ(r.status, TakeStatus::Processed) << r.error;
  EXPECT_EQ(emitted(store, id)["axes"]["frame"], "world");
  std::ifstream gin(store.dir(id) / "out" / "take.gltf");
  const auto gltf = nlohmann::json::parse(gin);
  EXPECT_FALSE(gltf.contains("meshes"));
  for (const auto& s : gltf["animations"][0]["samplers"]) EXPECT_EQ(s["interpolation"], "LINEAR");
  EXPECT_EQ(gltf["nodes"][1]["extras"]["input_frame"], "world");
  EXPECT_EQ(gltf["nodes"][1]["extras"]["sampling"], "linear:50");
  std::ifstream bin(store.dir(id) / "out" / "take.bvh");
  const std::string bvh((std::istreambuf_iterator<char>(bin)), std::istreambuf_iterator<char>());
  EXPECT_NE(bvh.find("Frame Time: 0.05\n"), std::string::npos) << bvh.substr(0, 400);
}

TEST(SessionProcessor, ATakeNotRecordedIsRefusedAndLeftAsItWas) {
  const fs::path spool = fresh_spool("refused");
  SessionStore store(spool);
  const std::string id = store.create(0);  // still recording
  const ProcessOutcome r = process_session(store, id, config_with(true, spool), nullptr, {});
  EXPECT_EQ(r.status, TakeStatus::Failed);
  EXPECT_NE(r.error.find("cannot start processing a take that is recording"), std::string::npos)
      << r.error;
  EXPECT_EQ(store.read(id)->status, TakeStatus::Recording);
}

TEST(SessionProcessor, ATakeThatLostSamplesEndsIncompleteAndSaysHowMany) {
  const fs::path spool = fresh_spool("lost");
  SessionStore store(spool);
  // 3 samples refused by a full disk, and one written sample corrupted.
  const std::string id = record_take(store, 3);
  const fs::path journal = store.dir(id) / "journal.wjl";
  std::string data;
  {
    std::ifstream in(journal, std::ios::binary);
    data.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::size_t pos = 0;
  for (int i = 0; i < 40; ++i) pos = data.find('\n', pos) + 1;
  data[pos + 3] = static_cast<char>(data[pos + 3] ^ 0x04);
  std::ofstream(journal, std::ios::binary | std::ios::trunc) << data;
  const ProcessOutcome r = process_session(store, id, config_with(true, spool), nullptr, {});
  ASSERT_EQ(r.status, TakeStatus::Incomplete) << r.error;
  EXPECT_EQ(r.samples, 90u);
  EXPECT_EQ(r.samples_lost, 4u);
  const TakeRecord rec = *store.read(id);
  EXPECT_EQ(rec.status, TakeStatus::Incomplete);
  EXPECT_EQ(rec.samples_lost, 4u);
  EXPECT_EQ(rec.samples, 90u);
  ASSERT_FALSE(rec.warnings.empty());
  EXPECT_EQ(rec.warnings.front(),
            "4 samples lost: 3 could not be written to the journal, 1 missing from the journal, "
            "1 bad journal record skipped");
  EXPECT_EQ(rec.files, std::vector<std::string>{"take.json"});  // still processed and emitted
  // Its files are uploaded, and it stays incomplete.
  EXPECT_EQ(store.acked(id, "take.json", "ab", true).status, TakeStatus::Incomplete);
}

TEST(SessionProcessor, ARecoveredTakeKnowsTheSamplesAFullDiskRefused) {
  const fs::path spool = fresh_spool("refused");
  SessionStore store(spool);
  const std::int64_t t0 = 5'000'000'000;
  const std::string id = store.create(t0);
  {
    JournalWriter w(store.dir(id) / "journal.wjl", id, t0);
    for (int i = 0; i < 40; ++i)
      w.append(JournalSample{t0 + i * 33'000'000, kStart + Eigen::Vector3d(i, 0, 0),
                             Eigen::Quaterniond::Identity()});
  }
  // What the writer leaves when 3 samples were refused and the next one
  // fitted, then the daemon was killed (no end record, no recorder count).
  std::ofstream(store.dir(id) / "journal.wjl", std::ios::binary | std::ios::app)
      << journal_record("L 3") << journal_record("S 6452000000 40 0 0 1 0 0 0");
  store.recovered(id);
  const ProcessOutcome r = process_session(store, id, config_with(true, spool), nullptr, {});
  ASSERT_EQ(r.status, TakeStatus::Incomplete) << r.error;
  EXPECT_EQ(r.samples, 41u);
  EXPECT_EQ(r.samples_lost, 3u);
  const TakeRecord rec = *store.read(id);
  ASSERT_FALSE(rec.warnings.empty());
  EXPECT_EQ(rec.warnings.front(), "3 samples lost: 3 could not be written to the journal");
}

TEST(SessionProcessor, ATakeKilledBeforeItsJournalIsEmptyNotFailed) {
  const fs::path spool = fresh_spool("nojournal");
  SessionStore store(spool);
  const std::string id = store.create(0);  // killed here, before the journal
  store.recovered(id);
  const ProcessOutcome r = process_session(store, id, config_with(true, spool), nullptr, {});
  EXPECT_EQ(r.status, TakeStatus::Empty) << r.error;
  const TakeRecord rec = *store.read(id);
  EXPECT_EQ(rec.status, TakeStatus::Empty);
  EXPECT_TRUE(rec.error.empty()) << rec.error;
  EXPECT_EQ(rec.samples, 0u);
  // An empty journal file (killed while creating it) is the same.
  const std::string id2 = store.create(0);
  std::ofstream(store.dir(id2) / "journal.wjl").flush();
  store.recovered(id2);
  EXPECT_EQ(process_session(store, id2, config_with(true, spool), nullptr, {}).status,
            TakeStatus::Empty);
}

TEST(SessionProcessor, ATakeTheOutboxRefusesGoesBackToRecordedForAnotherTry) {
  const fs::path spool = fresh_spool("outbox");
  SessionStore store(spool);
  const std::string id = record_take(store);
  wandrec::net::Outbox box(spool / "outbox");
  fs::rename(spool / "outbox", spool / "outbox-away");  // gone while processing
  const ProcessOutcome r = process_session(store, id, config_with(true, spool), &box, {});
  EXPECT_EQ(r.status, TakeStatus::Recorded);
  EXPECT_FALSE(r.error.empty());
  EXPECT_EQ(store.read(id)->status, TakeStatus::Recorded);
  fs::rename(spool / "outbox-away", spool / "outbox");
  const ProcessOutcome again = process_session(store, id, config_with(true, spool), &box, {});
  ASSERT_EQ(again.status, TakeStatus::Processed) << again.error;
  EXPECT_EQ(box.pending_count(), 1u);
  EXPECT_EQ(store.read(id)->status, TakeStatus::Processed);
}
