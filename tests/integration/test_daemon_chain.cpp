// SPDX-License-Identifier: MIT
// The daemon end to end, as processes on loopback: replayed frames and
// button events -> wandrecd -> `wandrec receive`; crash recovery; bad input;
// a full disk mid-take, an outbox that cannot be listed, a second daemon on
// the spool, start-up problems that --check-config must find; and a
// campaign of random faults (kills, a flapping receiver, a full disk, a
// corrupted outbox file) against the whole chain.
// Frames are rendered once per build tree by `wandrec render` from a known
// crescent trajectory, so the recorded samples have a ground truth.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <set>
#include <thread>

#include "daemon/journal.hpp"
#include "pipeline/io/csv.hpp"
#include "tests/integration/process_runner.hpp"
#include "tests/net/mosquitto_broker.hpp"
#include "tests/net/mqtt_subscriber.hpp"
#include "tests/support/programs.hpp"
#include "tests/support/skip.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using wandrec::test::program_argv;
using wandrec::testing::Child;
using wandrec::testing::read_file;
using wandrec::testing::wait_until;
using wandrec::testing::write_file;

namespace {
const fs::path kBin = WANDREC_BINARY_DIR;
const fs::path kSrc = WANDREC_SOURCE_DIR;
constexpr int kFrames = 75;  // t = i / 30 s
constexpr double kFps = 30.0;

// Ground truth: a crescent in front of the camera, cube tilted 35 degrees
// about (1,1,0) so that two or three faces are visible.
Eigen::Vector3d truth(double t) {
  const double u = t / ((kFrames - 1) / kFps);
  const double th = M_PI * (0.15 + 0.7 * u);
  return {120.0 * std::cos(th), -60.0 * std::sin(th) + 20.0,
          500.0 + 30.0 * std::sin(2.0 * M_PI * u)};
}

// Rendered once into the build tree (a temporary directory renamed into
// place, so parallel tests agree on one copy).
fs::path frames_dir() {
  const fs::path dir = kBin / "test-tmp" / "integration-frames";
  if (fs::exists(dir / "frames.csv")) return dir;
  const fs::path tmp = kBin / "test-tmp" / ("integration-frames.tmp" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  std::string csv = "t,x,y,z,qw,qx,qy,qz\n";
  const double a = 35.0 * M_PI / 180.0;
  const double s = std::sin(a / 2) / std::sqrt(2.0);
  for (int i = 0; i < kFrames; ++i) {
    const double t = i / kFps;
    const auto p = truth(t);
    char row[256];
    std::snprintf(row, sizeof row, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,0\n", t, p.x(), p.y(),
                  p.z(), std::cos(a / 2), s, s);
    csv += row;
  }
  write_file(tmp / "trajectory.csv", csv);
  Child render(
      program_argv("tools/wandrec", {"render", "--trajectory", (tmp / "trajectory.csv").string(),
                                     "--cube", (kSrc / "config/cube-50mm.toml").string(),
                                     "--camera", (kSrc / "config/camera-640x480.toml").string(),
                                     "--out", (tmp / "frames").string(), "--supersample", "1"}),
      tmp / "render.log");
  const auto rc = render.wait(120s);
  if (rc != 0) throw std::runtime_error("wandrec render failed: " + render.log_text());
  std::error_code ec;
  fs::rename(tmp / "frames", dir, ec);  // loses the race harmlessly
  fs::remove_all(tmp);
  if (!fs::exists(dir / "frames.csv")) throw std::runtime_error("no rendered frames");
  return dir;
}

std::uint16_t free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

struct Options {
  std::string pace = "fast";
  std::uint16_t port = 0;  // 0: uploads disabled
  std::string events =
      "t,button,action\n0.2,record,press\n0.3,record,release\n"
      "2.2,record,press\n2.3,record,release\n";
};

class DaemonChain : public ::testing::Test {
 protected:
  void SetUp() override {
    frames = frames_dir();
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir = kBin / "test-tmp" /
          (std::string("chain-") + info->name() + "-" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
  }

  // The journal of the take being recorded once it holds at least `samples`
  // samples (within 60 s), or an empty path.
  fs::path journal_with(std::size_t samples) {
    fs::path journal;
    const bool ok = wait_until(
        [&] {
          const fs::path root = dir / "spool/sessions";
          if (!fs::exists(root)) return false;
          for (const auto& e : fs::directory_iterator(root)) journal = e.path() / "journal.wjl";
          return !journal.empty() && fs::exists(journal) &&
                 wandrec::daemon::read_journal(journal).samples.size() >= samples;
        },
        60s);
    return ok ? journal : fs::path();
  }

  fs::path write_config(const Options& o, const std::string& name = "wandrec.toml") {
    write_file(dir / "events.csv", o.events);
    std::string t;
    t += "[daemon]\nspool_dir = \"spool\"\ncontrol_socket = \"" + sock_path.string() +
         "\"\nlog_level = "
         "\"debug\"\n";
    t += "[camera]\nsource = \"replay\"\n[camera.replay]\ndir = \"" + frames.string() +
         "\"\npace = \"" + o.pace + "\"\n";
    t += "[tracker]\ncube = \"" + (kSrc / "config/cube-50mm.toml").string() + "\"\ncamera = \"" +
         (kSrc / "config/camera-640x480.toml").string() + "\"\n";
    t += "[buttons]\nsource = \"replay\"\n[buttons.replay]\nfile = \"events.csv\"\n";
    t += "[pipeline]\nrd = 5000.0\n";
    t += "[emit]\nformats = \"mrs,gltf,json\"\n";
    if (o.port) {
      make_pki();
      t += "[server]\nhost = \"127.0.0.1\"\nport = " + std::to_string(o.port) +
           "\nbackoff_initial_ms = 50\nbackoff_max_ms = 200\nconnect_timeout_ms = 1000\n" +
           "ca_file = \"pki/wands/chain-wand/ca.crt\"\ncert_file = " +
           "\"pki/wands/chain-wand/wand.crt\"\nkey_file = \"pki/wands/chain-wand/wand.key\"\n";
    } else {
      t += "[server]\nenabled = false\n";
    }
    write_file(dir / name, t);
    return dir / name;
  }

  // A throwaway PKI made with `wandrec pki` (once per test): the receiver's
  // files in pki/, the wand "chain-wand" in pki/wands/chain-wand/.
  void make_pki() {
    if (fs::exists(dir / "pki/ca.crt")) return;
    for (std::vector<std::string> args :
         {std::vector<std::string>{"pki", "init", (dir / "pki").string()},
          std::vector<std::string>{"pki", "enroll", (dir / "pki").string(), "chain-wand"}}) {
      Child c(program_argv("tools/wandrec", args), dir / "pki.log");
      ASSERT_EQ(c.wait(60s), std::optional<int>(0)) << c.log_text();
    }
  }

  std::unique_ptr<Child> daemon(const fs::path& config, const std::string& log, bool once = true) {
    std::vector<std::string> argv = program_argv("daemon/wandrecd", {"-c", config.string()});
    if (once) argv.push_back("--once");
    return std::make_unique<Child>(argv, dir / log);
  }

  // Starts `wandrec receive`; returns it once it listens (port from its log).
  std::unique_ptr<Child> receiver(std::uint16_t& port, const std::string& log,
                                  std::vector<std::string> extra = {}) {
    make_pki();
    std::vector<std::string> argv = program_argv(
        "tools/wandrec", {"receive", "--listen", "127.0.0.1:" + std::to_string(port), "--dir",
                          (dir / "received").string(), "--pki", (dir / "pki").string()});
    argv.insert(argv.end(), extra.begin(), extra.end());
    auto c = std::make_unique<Child>(argv, dir / log);
    std::smatch m;
    const std::regex re("listening on 127\\.0\\.0\\.1:([0-9]+)");
    EXPECT_TRUE(wait_until(
        [&] {
          const std::string text = c->log_text();
          if (!std::regex_search(text, m, re)) return false;
          port = static_cast<std::uint16_t>(std::stoi(m[1]));
          return true;
        },
        20s))
        << c->log_text();
    return c;
  }

  std::vector<nlohmann::json> sessions() const {
    std::vector<nlohmann::json> out;
    const fs::path root = dir / "spool/sessions";
    if (!fs::exists(root)) return out;
    std::vector<fs::path> dirs;
    for (const auto& e : fs::directory_iterator(root)) dirs.push_back(e.path());
    std::sort(dirs.begin(), dirs.end());
    for (const auto& d : dirs) {
      try {
        out.push_back(nlohmann::json::parse(read_file(d / "session.json")));
      } catch (const std::exception&) {
        out.push_back(nlohmann::json::object());
      }
    }
    return out;
  }

  // Every emitted file of the session equals the receiver's copy, byte for byte.
  void expect_received(const nlohmann::json& s) {
    const std::string id = s.at("id");
    const auto files = s.at("files");
    ASSERT_GE(files.size(), 3u);
    std::size_t stored = 0;
    for (const auto& e : fs::directory_iterator(dir / "received/chain-wand" / id)) {
      if (e.is_regular_file()) ++stored;
    }
    EXPECT_EQ(stored, files.size()) << "each file stored exactly once";
    for (const auto& f : files) {
      const std::string name = f;
      const std::string mine = read_file(dir / "spool/sessions" / id / "out" / name);
      ASSERT_FALSE(mine.empty()) << name;
      EXPECT_EQ(read_file(dir / "received/chain-wand" / id / name), mine) << name;
    }
  }

  // The spool holds one take, uploaded, and the receiver has its files.
  void expect_one_uploaded() {
    const auto s = sessions();
    ASSERT_EQ(s.size(), 1u);
    EXPECT_EQ(s[0].value("status", ""), "uploaded") << s[0].dump(2);
    expect_received(s[0]);
  }

  // Waits until the spool holds one take, with `status`.
  bool wait_for_one(const std::string& status) const {
    return wait_until(
        [&] {
          const auto s = sessions();
          return s.size() == 1 && s[0].value("status", "") == status;
        },
        60s);
  }

  // Each config text makes both --check-config and start exit 2 with a
  // message matching its regex.
  void expect_rejected(const std::vector<std::pair<std::string, std::string>>& cases,
                       const std::string& log) {
    int n = 0;
    for (const auto& [text, expected] : cases) {
      const fs::path cfg = dir / "wandrec.toml";
      write_file(cfg, text);
      for (bool check : {true, false}) {
        std::vector<std::string> argv = program_argv("daemon/wandrecd", {"-c", cfg.string()});
        if (check) argv.push_back("--check-config");
        Child c(argv, dir / (log + std::to_string(n++) + ".log"));
        EXPECT_EQ(c.wait(30s), 2) << c.log_text();
        EXPECT_TRUE(std::regex_search(c.log_text(), std::regex(expected)))
            << "expected /" << expected << "/ in: " << c.log_text();
      }
    }
  }

  fs::path frames;
  fs::path dir;
  // Short, because a Unix socket path is limited to 107 bytes.
  fs::path sock_path = fs::path("/tmp") / ("wandrec-it-" + std::to_string(::getpid()) + ".sock");
};

// Frames recorded between the two record presses (0.2 s and 2.2 s).
constexpr std::size_t kTakeFrames = 60;  // i = 6 .. 65

// With [mqtt], every tracked pose goes out on wandrec/live/<client>/pose
// (30 frames/s here, under the 60 Hz limit): the take's frames as
// "recording" with its session id, the others "idle", at the rendered
// positions.
TEST_F(DaemonChain, LivePoseStreamWhileRecording) {
  fs::create_directories(dir / "broker");
  wandrec::net::test::MosquittoBroker broker(dir / "broker");
  wandrec::net::test::MqttSubscriber sub(broker.port(), "wandrec/live/#", "", false, 0);
  ASSERT_TRUE(wait_until([&] { return sub.subscribed(); }, 5s));
  const std::string mqtt = "[mqtt]\nhost = \"127.0.0.1\"\nport = " + std::to_string(broker.port()) +
                           "\nclient = \"wand-live\"\n";
  const fs::path config = write_config({.pace = "realtime"});
  write_file(config, read_file(config) + mqtt);
  auto d = daemon(config, "daemon.log");
  ASSERT_EQ(d->wait(90s), 0) << d->log_text();
  std::this_thread::sleep_for(200ms);
  const auto s = sessions();
  ASSERT_EQ(s.size(), 1u);
  const std::string id = s[0].at("id");
  const auto msgs = sub.messages();
  std::size_t recording = 0, idle = 0;
  double t0 = 0, last_t = 0;
  std::vector<double> sq(11, 0.0);  // by the frame index of the first message (a busy
                                    // machine's tracker may skip frames)
  for (const auto& m : msgs) {
    EXPECT_EQ(m.topic, "wandrec/live/wand-live/pose");
    const auto j = nlohmann::json::parse(m.payload);
    const double t = j.at("t");
    if (&m == &msgs.front()) t0 = t;
    EXPECT_GT(t, last_t);
    last_t = t;
    const Eigen::Vector3d p(j["position_mm"][0], j["position_mm"][1], j["position_mm"][2]);
    // frame i was captured at start + i/30 s; the first message is frame 0
    for (std::size_t k0 = 0; k0 < sq.size(); ++k0) {
      const double frame_t = (std::round((t - t0) * kFps) + static_cast<double>(k0)) / kFps;
      sq[k0] += (p - truth(frame_t)).squaredNorm();
    }
    if (j["state"] == "recording") {
      ++recording;
      EXPECT_EQ(j["session"], id);
    } else {
      ++idle;
      EXPECT_EQ(j["state"], "idle");
      EXPECT_EQ(j["session"], "");
    }
  }
  EXPECT_GE(msgs.size(), std::size_t{kFrames} / 2) << d->log_text();
  EXPECT_LE(msgs.size(), std::size_t{kFrames});
  EXPECT_GE(recording, kTakeFrames / 2);
  EXPECT_LE(recording, kTakeFrames + 3);
  EXPECT_GT(idle, 2u);
  const double best = *std::min_element(sq.begin(), sq.end());
  EXPECT_LT(std::sqrt(best / static_cast<double>(msgs.size())), 3.0) << "RMS vs truth, mm";
}

TEST_F(DaemonChain, FullReplayChainArrivesByteIdentical) {
  std::uint16_t port = 0;
  auto recv = receiver(port, "receiver.log");
  auto d = daemon(write_config({.port = port}), "daemon.log");
  ASSERT_EQ(d->wait(90s), 0) << d->log_text();
  const auto s = sessions();
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].value("status", ""), "uploaded") << s[0].dump(2);
  EXPECT_EQ(s[0].value("samples", 0u), kTakeFrames);
  EXPECT_GE(s[0].value("keyframes", 0u), 2u);
  expect_received(s[0]);
  // The take's frames, in session.json and report.json: fast replay hands
  // every frame to the tracker (none dropped), each tracked one gave a pose.
  const nlohmann::json report = nlohmann::json::parse(
      read_file(dir / "spool/sessions" / s[0].at("id").get<std::string>() / "report.json"));
  ASSERT_TRUE(report.contains("frames")) << report.dump(2);
  EXPECT_EQ(report["frames"], s[0].at("frames"));
  EXPECT_EQ(report["frames"].value("dropped", -1), 0);
  EXPECT_GE(report["frames"].value("tracked", 0u), kTakeFrames / 2);
  EXPECT_LE(report["frames"].value("tracked", 0u), report["frames"].value("frames", 0u));
  // The raw samples match the rendered ground truth (frame 6 is sample 0).
  const auto samples = wandrec::pipeline::read_samples_csv(
      dir / "spool/sessions" / s[0].at("id").get<std::string>() / "samples.csv");
  ASSERT_EQ(samples.size(), kTakeFrames);
  double sq = 0.0;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    EXPECT_NEAR(samples[k].t, k / kFps, 1e-6);
    sq += (samples[k].p - truth((k + 6) / kFps)).squaredNorm();
  }
  EXPECT_LT(std::sqrt(sq / samples.size()), 3.0) << "RMS position error vs ground truth, mm";
}

TEST_F(DaemonChain, ReceiverDownAtStartThenUp) {
  std::uint16_t port = free_port();
  auto d = daemon(write_config({.port = port}), "daemon.log");
  // Processed, but nowhere to go yet.
  ASSERT_TRUE(wait_for_one("processed")) << d->log_text();
  std::this_thread::sleep_for(500ms);  // several failed connection attempts
  EXPECT_TRUE(d->running());
  EXPECT_FALSE(fs::exists(dir / "received"));
  auto recv = receiver(port, "receiver.log");
  ASSERT_EQ(d->wait(60s), 0) << d->log_text();
  const auto s = sessions();
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].value("status", ""), "uploaded");
  expect_received(s[0]);
  EXPECT_TRUE(fs::is_empty(dir / "spool/outbox") ||
              std::none_of(fs::directory_iterator(dir / "spool/outbox"), fs::directory_iterator(),
                           [](const fs::directory_entry& e) { return e.is_regular_file(); }));
}

TEST_F(DaemonChain, ReceiverGoneMidTransferResendsAndStoresOnce) {
  std::uint16_t port = free_port();
  // The first receiver leaves after its first ack, while the daemon still
  // has files to send on that connection.
  auto first = receiver(port, "receiver1.log", {"--once", "1"});
  auto d = daemon(write_config({.port = port}), "daemon.log");
  ASSERT_EQ(first->wait(60s), 0) << first->log_text();
  EXPECT_TRUE(d->running());
  auto second = receiver(port, "receiver2.log");
  ASSERT_EQ(d->wait(60s), 0) << d->log_text();
  expect_one_uploaded();
}

TEST_F(DaemonChain, SigkillMidRecordingIsRecoveredOnRestart) {
  const auto config =
      write_config({.pace = "realtime", .events = "t,button,action\n0.1,record,press\n"});
  auto d = daemon(config, "daemon1.log", false);
  const fs::path journal = journal_with(25);
  ASSERT_FALSE(journal.empty()) << d->log_text();
  d->signal(SIGKILL);
  ASSERT_EQ(d->wait(10s), 128 + SIGKILL);
  const auto at_kill = wandrec::daemon::read_journal(journal);
  EXPECT_FALSE(at_kill.end.has_value());
  EXPECT_LT(at_kill.samples.size(), 70u) << "killed mid-take";
  EXPECT_EQ(sessions().at(0).value("status", ""), "recording");

  // Restart without button presses: only the recovered take is processed.
  write_file(dir / "events.csv", "t,button,action\n");
  auto d2 = daemon(config, "daemon2.log");
  ASSERT_EQ(d2->wait(90s), 0) << d2->log_text();
  const auto s = sessions();
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].value("status", ""), "processed") << s[0].dump(2);
  EXPECT_TRUE(s[0].value("recovered", false));
  EXPECT_EQ(s[0].value("samples", 0u), at_kill.samples.size());
  EXPECT_GE(s[0].value("keyframes", 0u), 2u);
  const auto samples = wandrec::pipeline::read_samples_csv(journal.parent_path() / "samples.csv");
  ASSERT_EQ(samples.size(), at_kill.samples.size());
  EXPECT_EQ(samples.back().p, at_kill.samples.back().p);
}

TEST_F(DaemonChain, CorruptJournalTailIsRecoveredUpToLastGoodRecord) {
  const auto config = write_config({.events = "t,button,action\n"});
  const fs::path sdir = dir / "spool/sessions/20260101-000000-abcd";
  fs::create_directories(sdir);
  write_file(sdir / "session.json", R"({"id":"20260101-000000-abcd","status":"recording"})");
  constexpr int kGood = 40;
  {
    wandrec::daemon::JournalWriter w(sdir / "journal.wjl", "20260101-000000-abcd", 0);
    for (int i = 0; i < kGood; ++i) {
      const double t = i / kFps;
      w.append(wandrec::daemon::JournalSample{
          static_cast<std::int64_t>(std::llround(t * 1e9)) + 1'000'000'000,
          Eigen::Vector3d(100.0 * std::cos(t), 100.0 * std::sin(t), 500.0),
          Eigen::Quaterniond::Identity()});
    }
  }
  const std::string good = read_file(sdir / "journal.wjl");
  // A record cut by the power failure, then garbage.
  write_file(sdir / "journal.wjl",
             good + wandrec::daemon::journal_record("S 99 1 2 3 1 0 0 0").substr(0, 12));
  auto d = daemon(config, "daemon.log");
  ASSERT_EQ(d->wait(90s), 1) << "a take lost a sample: " << d->log_text();
  const auto s = sessions();
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].value("status", ""), "incomplete") << s[0].dump(2);
  EXPECT_EQ(s[0].value("samples", 0), kGood);
  EXPECT_EQ(s[0].value("samples_lost", 0), 1);
  EXPECT_EQ(s[0]["warnings"].at(0),
            "1 sample lost: 1 missing from the journal, 1 bad journal "
            "record skipped");
  EXPECT_EQ(s[0]["journal"].value("records_bytes", 0u), good.size());
  EXPECT_NE(s[0]["journal"].value("tail_error", "").find("incomplete"), std::string::npos);
  const auto samples = wandrec::pipeline::read_samples_csv(sdir / "samples.csv");
  ASSERT_EQ(samples.size(), static_cast<std::size_t>(kGood));
  EXPECT_NEAR(samples.back().p.x(), 100.0 * std::cos((kGood - 1) / kFps), 1e-9);
}

TEST_F(DaemonChain, MalformedConfigIsRejectedAndNothingIsTouched) {
  const auto base = read_file(write_config({}));
  struct Case {
    std::string edit;      // appended to / replacing part of the config
    std::string expected;  // regex the error must match
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {base + "[extra]\nx = 1\n", "wandrec\\.toml:[0-9]+:[0-9]+: extra"},
      {std::regex_replace(base, std::regex("log_level = \"debug\""), "log_level = \"loud\""),
       "wandrec\\.toml:4:[0-9]+: daemon\\.log_level: unknown level \"loud\""},
      {std::regex_replace(base, std::regex("source = \"replay\"\n\\[camera"),
                          "source = \"replay\"\nsorce = 1\n[camera"),
       "wandrec\\.toml:[0-9]+:[0-9]+: camera\\.sorce"},
      {std::regex_replace(base, std::regex("enabled = false"), "port = 70000"),
       "wandrec\\.toml:[0-9]+:[0-9]+: server\\.port: must be in \\[1, 65535\\]"},
      {std::regex_replace(base, std::regex("rd = 5000.0"), "rd = -1.0"),
       "wandrec\\.toml:[0-9]+:[0-9]+: pipeline\\.rd"},
      {base + "[daemon\n", "wandrec\\.toml:[0-9]+:[0-9]+: "},
  };
  expect_rejected(cases, "bad");
  EXPECT_FALSE(fs::exists(dir / "spool"));
  EXPECT_FALSE(fs::exists(sock_path));
}

TEST_F(DaemonChain, MalformedEventsFileIsRejectedAndNothingIsTouched) {
  const auto cfg = write_config({.events = "t,button,action\n0.2,record,press\n0.9,record,push\n"});
  for (bool check : {true, false}) {
    std::vector<std::string> argv = program_argv("daemon/wandrecd", {"-c", cfg.string()});
    if (check) argv.push_back("--check-config");
    Child c(argv, dir / (check ? "check.log" : "run.log"));
    EXPECT_EQ(c.wait(30s), 2) << c.log_text();
    EXPECT_NE(
        c.log_text().find((dir / "events.csv").string() +
                          ":3:12: column 'action': expected 'press' or 'release', got 'push'"),
        std::string::npos)
        << c.log_text();
  }
  EXPECT_FALSE(fs::exists(dir / "spool"));
  EXPECT_FALSE(fs::exists(sock_path));
}

TEST_F(DaemonChain, ControlSocketStartsAndStopsATake) {
  // The rendered frames, slowed down 20x (50 s), so that even a loaded
  // machine has time to talk to the daemon; SIGTERM ends the test.
  fs::create_directories(dir / "slow");
  std::string csv = "t,file\n";
  for (int i = 0; i < kFrames; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "frame_%05d.png", i);
    csv += std::to_string(20.0 * i / kFps) + "," + (frames / name).string() + "\n";
  }
  write_file(dir / "slow/frames.csv", csv);
  frames = dir / "slow";
  auto d = daemon(write_config({.pace = "realtime", .events = "t,button,action\n"}), "daemon.log",
                  false);
  const fs::path sock = sock_path;
  ASSERT_TRUE(wait_until([&] { return fs::exists(sock); }, 30s)) << d->log_text();
  struct stat st {};
  ASSERT_EQ(::stat(sock.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  auto cli = [&](const std::string& cmd, const std::string& log) {
    Child c(program_argv("tools/wandrec", {cmd, "--socket", sock.string()}), dir / log);
    const auto rc = c.wait(30s);
    return std::make_pair(rc.value_or(-1), c.log_text());
  };
  auto [rc0, out0] = cli("status", "status0.log");
  EXPECT_EQ(rc0, 0) << out0;
  EXPECT_NE(out0.find("state: idle"), std::string::npos) << out0;
  auto [rc1, out1] = cli("start", "start1.log");
  EXPECT_EQ(rc1, 0) << out1;
  auto [rc2, out2] = cli("start", "start2.log");
  EXPECT_EQ(rc2, 1) << out2;
  EXPECT_NE(out2.find("already recording"), std::string::npos) << out2;
  ASSERT_TRUE(wait_until(
      [&] {
        const auto s = sessions();
        if (s.size() != 1) return false;
        const fs::path j = dir / "spool/sessions" / s[0].value("id", "") / "journal.wjl";
        return fs::exists(j) && wandrec::daemon::read_journal(j).samples.size() >= 3;
      },
      60s))
      << d->log_text();
  auto [rc3, out3] = cli("status", "status1.log");
  EXPECT_NE(out3.find("state: recording"), std::string::npos) << out3;
  EXPECT_NE(out3.find(" late, "), std::string::npos) << out3;
  EXPECT_NE(out3.find(" dropped"), std::string::npos) << out3;
  auto [rc4, out4] = cli("stop", "stop.log");
  EXPECT_EQ(rc4, 0) << out4;
  auto [rc5, out5] = cli("stop", "stop2.log");
  EXPECT_EQ(rc5, 1) << out5;
  ASSERT_TRUE(wait_for_one("processed")) << d->log_text();
  auto [rc6, out6] = cli("sessions", "sessions.log");
  EXPECT_EQ(rc6, 0);
  const auto s = sessions();
  EXPECT_NE(out6.find(s[0].at("id").get<std::string>()), std::string::npos) << out6;
  EXPECT_EQ(s[0].value("end_reason", ""), "control");
  EXPECT_GE(s[0].value("samples", 0), 3);
  EXPECT_LE(s[0].value("samples", 0), kFrames);
  d->signal(SIGTERM);
  EXPECT_EQ(d->wait(30s), 0) << d->log_text();
  EXPECT_FALSE(fs::exists(sock));
  auto [rc7, out7] = cli("status", "status2.log");
  EXPECT_EQ(rc7, 2) << out7;
}

TEST_F(DaemonChain, NotifiesSystemdReadyStatusWatchdogStopping) {
  // A stand-in for systemd's notification socket.
  const fs::path sock = fs::path("/tmp") / ("wandrec-notify-" + std::to_string(::getpid()));
  fs::remove(sock);
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::snprintf(a.sun_path, sizeof a.sun_path, "%s", sock.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  timeval tv{0, 200000};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  const auto config = write_config({.pace = "realtime"});
  Child d(program_argv("daemon/wandrecd", {"-c", config.string(), "--once"}), dir / "daemon.log",
          {"NOTIFY_SOCKET=" + sock.string(), "WATCHDOG_USEC=400000"});
  std::vector<std::string> messages;
  const auto deadline = std::chrono::steady_clock::now() + 90s;
  while (std::chrono::steady_clock::now() < deadline) {
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n > 0) messages.emplace_back(buf, static_cast<std::size_t>(n));
    if (!messages.empty() && messages.back() == "STOPPING=1") break;
  }
  ::close(fd);
  fs::remove(sock);
  ASSERT_EQ(d.wait(30s), 0) << d.log_text();
  auto count = [&](const std::string& prefix) {
    return std::count_if(messages.begin(), messages.end(),
                         [&](const std::string& m) { return m.rfind(prefix, 0) == 0; });
  };
  ASSERT_FALSE(messages.empty());
  EXPECT_EQ(count("READY=1"), 1);
  EXPECT_EQ(messages.back(), "STOPPING=1");
  EXPECT_GE(count("STATUS=idle"), 1);
  EXPECT_GE(count("STATUS=recording session "), 1);
  // The take lasts 2 s and the daemon runs longer: pings every 200 ms.
  EXPECT_GE(count("WATCHDOG=1"), 5);
  const auto ready = std::find(messages.begin(), messages.end(), "READY=1");
  const auto rec = std::find_if(messages.begin(), messages.end(), [](const std::string& m) {
    return m.rfind("STATUS=recording", 0) == 0;
  });
  EXPECT_LT(ready - messages.begin(), rec - messages.begin()) << "READY before recording";
}

// A disk that fills during a take and empties again (the journal's file
// size limit lowered for 400 ms): the samples refused are counted, the
// journal stays intact, and the take ends "incomplete" naming how many.
TEST_F(DaemonChain, FullDiskMidTakeEndsIncompleteWithTheCount) {
  auto d = daemon(write_config({.pace = "realtime"}), "daemon.log");
  const fs::path journal = journal_with(5);
  ASSERT_FALSE(journal.empty()) << d->log_text();
  rlimit old{};
  ASSERT_EQ(::prlimit(d->pid(), RLIMIT_FSIZE, nullptr, &old), 0);
  rlimit full = old;
  full.rlim_cur = fs::file_size(journal) + 60;  // part of one more record fits
  ASSERT_EQ(::prlimit(d->pid(), RLIMIT_FSIZE, &full, nullptr), 0);
  std::this_thread::sleep_for(400ms);
  ASSERT_EQ(::prlimit(d->pid(), RLIMIT_FSIZE, &old, nullptr), 0);
  ASSERT_EQ(d->wait(90s), 1) << d->log_text();
  const auto s = sessions();
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].value("status", ""), "incomplete") << s[0].dump(2);
  const std::size_t unwritten = s[0].value("samples_unwritten", 0u);
  EXPECT_GE(unwritten, 3u) << "400 ms at 30 frames/s";
  EXPECT_EQ(s[0].value("samples_lost", 0u), unwritten);
  EXPECT_EQ(s[0].value("samples", 0u), s[0].value("samples_recorded", 0u));
  EXPECT_GE(s[0].value("samples", 0u), 10u) << "recording went on after the disk had room";
  EXPECT_EQ(s[0]["journal"].value("tail_error", "x"), "") << "a partial record was left";
  EXPECT_EQ(s[0]["warnings"].at(0), std::to_string(unwritten) +
                                        " samples lost: " + std::to_string(unwritten) +
                                        " could not be written to the journal");
  EXPECT_NE(d->log_text().find(std::to_string(unwritten) + " samples lost"), std::string::npos);
}

// The outbox directory disappears (renamed away) while a take waits to be
// uploaded: the daemon keeps running, counts the failed listings in
// `status`, and uploads once the directory is back.
TEST_F(DaemonChain, UnlistableOutboxIsCountedAndRetried) {
  std::uint16_t port = free_port();
  auto d = daemon(write_config({.port = port}), "daemon.log");
  ASSERT_TRUE(wait_for_one("processed")) << d->log_text();
  fs::rename(dir / "spool/outbox", dir / "spool/outbox-away");
  std::this_thread::sleep_for(1000ms);  // five status ticks
  ASSERT_TRUE(d->running()) << d->log_text();
  Child st(program_argv("tools/wandrec", {"status", "--socket", sock_path.string(), "--json"}),
           dir / "status.log");
  ASSERT_EQ(st.wait(30s), 0) << st.log_text();
  const auto reply = nlohmann::json::parse(st.log_text());
  EXPECT_GE(reply["outbox"].value("errors", 0), 3) << reply.dump(2);
  EXPECT_NE(reply["outbox"].value("last_error", "").find("cannot list outbox"), std::string::npos)
      << reply.dump(2);
  fs::rename(dir / "spool/outbox-away", dir / "spool/outbox");
  auto recv = receiver(port, "receiver.log");
  ASSERT_EQ(d->wait(60s), 0) << d->log_text();
  expect_one_uploaded();
}

TEST_F(DaemonChain, SecondDaemonOnTheSameSpoolIsRefused) {
  auto first = daemon(write_config({.pace = "realtime", .events = "t,button,action\n"}),
                      "daemon1.log", false);
  ASSERT_TRUE(wait_until([&] { return fs::exists(sock_path); }, 30s)) << first->log_text();
  const fs::path first_sock = sock_path;
  sock_path = fs::path("/tmp") / ("wandrec-it2-" + std::to_string(::getpid()) + ".sock");
  const auto second_config =
      write_config({.pace = "realtime", .events = "t,button,action\n"}, "second.toml");
  const std::string expected = "daemon.spool_dir " + (dir / "spool").string() +
                               ": in use by another wandrecd (pid " + std::to_string(first->pid()) +
                               ")";
  for (bool check : {true, false}) {
    std::vector<std::string> argv = program_argv("daemon/wandrecd", {"-c", second_config.string()});
    if (check) argv.push_back("--check-config");
    Child c(argv, dir / (check ? "check2.log" : "daemon2.log"));
    EXPECT_EQ(c.wait(30s), 2) << c.log_text();
    EXPECT_NE(c.log_text().find(expected), std::string::npos) << c.log_text();
  }
  EXPECT_FALSE(fs::exists(sock_path));
  first->signal(SIGTERM);
  EXPECT_EQ(first->wait(30s), 0) << first->log_text();
  // Released with its owner.
  Child again(program_argv("daemon/wandrecd", {"-c", second_config.string(), "--check-config"}),
              dir / "check3.log");
  EXPECT_EQ(again.wait(30s), 0) << again.log_text();
  EXPECT_FALSE(fs::exists(first_sock));
}

// Whatever makes start-up fail makes --check-config fail first, with the
// same message (systemd runs it as ExecStartPre: no restart loop).
TEST_F(DaemonChain, CheckConfigFindsWhatStartUpWouldFailOn) {
  const std::string base = read_file(write_config({}));
  write_file(dir / "a-file", "x");
  const fs::path not_a_socket =
      fs::path("/tmp") / ("wandrec-it-" + std::to_string(::getpid()) + ".file");
  write_file(not_a_socket, "keep");
  const std::string sock_line = "control_socket = \"" + sock_path.string() + "\"";
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {with("[daemon]\n", "[daemon]\ncontrol_group = \"no-such-group-wandrec\"\n"),
       "daemon\\.control_group: no group named \"no-such-group-wandrec\""},
      {with(sock_line, "control_socket = \"/tmp/" + std::string(110, 's') + "\""),
       "daemon\\.control_socket /tmp/s+: path is 115 bytes, a Unix socket path must be under 108"},
      {with(sock_line, "control_socket = \"" + not_a_socket.string() + "\""),
       "daemon\\.control_socket .*\\.file: exists and is not a socket"},
      {with("spool_dir = \"spool\"", "spool_dir = \"a-file\""),
       "daemon\\.spool_dir .*a-file: not a directory"},
      {with("spool_dir = \"spool\"", "spool_dir = \"a-file/spool\""),
       "daemon\\.spool_dir .*a-file/spool: cannot be created: .*a-file is not a directory"},
  };
  expect_rejected(cases, "startup");
  EXPECT_EQ(read_file(not_a_socket), "keep");
  fs::remove(not_a_socket);
}

// --check-config reads the TLS files as the uploader will, and names the
// key of the one at fault (start-up itself only retries: the files may be
// put in place later).
TEST_F(DaemonChain, CheckConfigFindsBadTlsFiles) {
  const std::string base = read_file(write_config({.port = 7450}));
  for (std::vector<std::string> args :
       {std::vector<std::string>{"pki", "enroll", (dir / "pki").string(), "second-wand"},
        std::vector<std::string>{"pki", "init", (dir / "other").string()},
        std::vector<std::string>{"pki", "enroll", (dir / "other").string(), "chain-wand"}}) {
    Child c(program_argv("tools/wandrec", args), dir / "pki2.log");
    ASSERT_EQ(c.wait(60s), std::optional<int>(0)) << c.log_text();
  }
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  const std::string cert = "cert_file = \"pki/wands/chain-wand/wand.crt\"";
  const std::string key = "key_file = \"pki/wands/chain-wand/wand.key\"";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {with(cert, "cert_file = \"pki/wands/none.crt\""),
       "server\\.cert_file: .*none\\.crt: cannot read: No such file or directory"},
      {with(key, "key_file = \"pki/wands/second-wand/wand.key\""),
       "server\\.key_file: .*second-wand/wand\\.key: does not belong to the certificate"},
  };
  int n = 0;
  for (const auto& [text, expected] : cases) {
    write_file(dir / "wandrec.toml", text);
    Child c(
        program_argv("daemon/wandrecd", {"-c", (dir / "wandrec.toml").string(), "--check-config"}),
        dir / ("tls" + std::to_string(n++) + ".log"));
    EXPECT_EQ(c.wait(30s), 2) << c.log_text();
    EXPECT_TRUE(std::regex_search(c.log_text(), std::regex(expected)))
        << "expected /" << expected << "/ in: " << c.log_text();
  }
  // A wand certificate of another CA, with its own key.
  std::string foreign = with(cert, "cert_file = \"other/wands/chain-wand/wand.crt\"");
  foreign.replace(foreign.find(key), key.size(), "key_file = \"other/wands/chain-wand/wand.key\"");
  write_file(dir / "wandrec.toml", foreign);
  Child c(
      program_argv("daemon/wandrecd", {"-c", (dir / "wandrec.toml").string(), "--check-config"}),
      dir / "tls-foreign.log");
  EXPECT_EQ(c.wait(30s), 2) << c.log_text();
  EXPECT_TRUE(std::regex_search(
      c.log_text(), std::regex("server\\.cert_file: .*other/wands/chain-wand/wand\\.crt: "
                               "not signed by the CA .* \\(server\\.ca_file\\)")))
      << c.log_text();
  // None of the three there (a wand not enrolled yet) passes, and the
  // summary says so; one of three missing does not (above).
  std::string none = with(cert, "cert_file = \"pki/none/wand.crt\"");
  none.replace(none.find(key), key.size(), "key_file = \"pki/none/wand.key\"");
  const std::string ca = "ca_file = \"pki/wands/chain-wand/ca.crt\"";
  ASSERT_NE(none.find(ca), std::string::npos) << none;
  none.replace(none.find(ca), ca.size(), "ca_file = \"pki/none/ca.crt\"");
  write_file(dir / "wandrec.toml", none);
  Child unenrolled(
      program_argv("daemon/wandrecd", {"-c", (dir / "wandrec.toml").string(), "--check-config"}),
      dir / "tls-none.log");
  EXPECT_EQ(unenrolled.wait(30s), 0) << unenrolled.log_text();
  EXPECT_TRUE(std::regex_search(unenrolled.log_text(),
                                std::regex("TLS +not enrolled yet: none of .*pki/none/ca\\.crt")))
      << unenrolled.log_text();
  // The good files pass.
  write_file(dir / "wandrec.toml", base);
  Child ok(
      program_argv("daemon/wandrecd", {"-c", (dir / "wandrec.toml").string(), "--check-config"}),
      dir / "tls-ok.log");
  EXPECT_EQ(ok.wait(30s), 0) << ok.log_text();
}

// A crash right after the uploader moved a corrupt job to outbox/failed/,
// before the take was told: at the next start the take learns it (the
// reason kept beside the job), and the acks of its other files do not make
// it "uploaded".
TEST_F(DaemonChain, AJobFailedJustBeforeACrashIsNotedAndKeepsTheTakeFromUploaded) {
  std::uint16_t port = free_port();
  const auto config = write_config({.port = port});
  auto d = daemon(config, "daemon1.log", false);
  ASSERT_TRUE(wait_for_one("processed")) << d->log_text();
  d->signal(SIGKILL);
  ASSERT_EQ(d->wait(10s), 128 + SIGKILL);
  const std::string id = sessions().at(0).at("id");
  fs::path job;
  for (const auto& e : fs::directory_iterator(dir / "spool/outbox"))
    if (e.is_regular_file() && e.path().filename().string().ends_with("+" + id + "+take.gltf"))
      job = e.path();
  ASSERT_FALSE(job.empty());
  write_file(dir / "spool/outbox/failed" / ("reason+" + job.filename().string()),
             "outbox job is corrupt: test\n");
  fs::rename(job, dir / "spool/outbox/failed" / job.filename());
  write_file(dir / "events.csv", "t,button,action\n");
  auto recv = receiver(port, "receiver.log");
  auto d2 = daemon(config, "daemon2.log");
  ASSERT_TRUE(d2->wait(60s).has_value()) << d2->log_text();
  const auto s = sessions().at(0);
  EXPECT_EQ(s.value("status", ""), "upload-failed") << s.dump(2);
  EXPECT_EQ(s.value("upload_rejected", nlohmann::json::object()).value("take.gltf", ""),
            "outbox job is corrupt: test")
      << s.dump(2);
  EXPECT_TRUE(fs::exists(dir / "received/chain-wand" / id / "take.mrs"));
  EXPECT_FALSE(fs::exists(dir / "received/chain-wand" / id / "take.gltf"));
}

// ---- the fault campaign ----

// A tmpfs mounted on `dir` for the life of this object (root only).
class Tmpfs {
 public:
  Tmpfs(const fs::path& dir, const std::string& size) : dir_(dir) {
    fs::create_directories(dir);
    const std::string opts = "size=" + size + ",mode=0755";
    if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, opts.c_str()) != 0)
      error_ = std::string("cannot mount a tmpfs on ") + dir.string() + ": " + std::strerror(errno);
  }
  ~Tmpfs() {
    if (error_.empty()) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  Tmpfs(const Tmpfs&) = delete;
  Tmpfs& operator=(const Tmpfs&) = delete;
  const std::string& error() const { return error_; }

  // Writes a file until the file system is full; returns the bytes written.
  std::size_t fill(const fs::path& file) const {
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600);
    if (fd < 0) return 0;
    const std::string chunk(1 << 16, 'f');
    std::size_t total = 0;
    for (;;) {
      const ssize_t n = ::write(fd, chunk.data(), chunk.size());
      if (n <= 0) break;
      total += static_cast<std::size_t>(n);
    }
    ::close(fd);
    return total;
  }

 private:
  fs::path dir_;
  std::string error_;
};

// Random faults against the whole chain, the seed printed (set
// WANDREC_FAULT_SEED to replay one): >= 21 SIGKILLs of wandrecd, taken in
// turn while a take records, while it is processed and while its files are
// uploaded; the receiver SIGKILLed and restarted or SIGSTOPped for a while
// at random moments; the spool's tmpfs filled to the last byte during a
// take until a journal write is refused, the take then killed while it
// records; one queued outbox file corrupted on disk. Then one clean
// run with --once. Every take whose journal was seen holding samples is
// still there and settled, none twice, the receiver holds each uploaded
// file once and byte-identical, the corrupted copy was never sent, and
// every take that lost samples says `incomplete` and how many.
TEST_F(DaemonChain, FaultCampaignLosesDuplicatesAndCorruptsNothing) {
  if (::geteuid() != 0) WANDREC_SKIP_UNLESS_CI("the disk-full tmpfs of the campaign needs root");
  Tmpfs tmpfs(dir / "spool", "64m");
  if (!tmpfs.error().empty()) WANDREC_SKIP_UNLESS_CI(tmpfs.error());

  const char* seed_env = std::getenv("WANDREC_FAULT_SEED");
  const std::uint32_t seed =
      seed_env ? static_cast<std::uint32_t>(std::stoul(seed_env)) : std::random_device{}();
  std::printf("fault campaign seed %u (WANDREC_FAULT_SEED=%u replays it)\n", seed, seed);
  std::mt19937 rng(seed);
  auto uniform = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };

  std::uint16_t port = 0;
  int receivers = 0;
  auto recv = receiver(port, "receiver0.log");
  const auto config = write_config({.pace = "realtime", .port = port});
  const fs::path sessions_dir = dir / "spool/sessions";
  // The full disk's take is longer (each frame three times, 7.5 s): a tmpfs
  // refuses a write only when the journal needs a new page, so the disk
  // stays full until the daemon says a write failed.
  fs::create_directories(dir / "repeat");
  std::string repeat = "t,file\n";
  for (int i = 0; i < 3 * kFrames; ++i) {
    char row[512];
    std::snprintf(row, sizeof row, "%.6f,%s/frame_%05d.png\n", i / kFps, frames.c_str(), i / 3);
    repeat += row;
  }
  write_file(dir / "repeat/frames.csv", repeat);
  write_file(dir / "events-long.csv",
             "t,button,action\n0.2,record,press\n0.3,record,release\n7.2,record,press\n"
             "7.3,record,release\n");
  std::string long_config = read_file(config);
  long_config.replace(long_config.find(frames.string()), frames.string().size(),
                      (dir / "repeat").string());
  long_config.replace(long_config.find("file = \"events.csv\""), 19, "file = \"events-long.csv\"");
  write_file(dir / "long.toml", long_config);

  auto session_ids = [&] {
    std::set<std::string> ids;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(sessions_dir, ec)) ids.insert(e.path().filename());
    return ids;
  };
  auto status_of = [&](const std::string& id) {
    try {
      return nlohmann::json::parse(read_file(sessions_dir / id / "session.json"))
          .value("status", "");
    } catch (const std::exception&) {
      return std::string();
    }
  };
  auto journal_samples = [&](const std::string& id) -> std::size_t {
    const fs::path j = sessions_dir / id / "journal.wjl";
    std::error_code ec;
    if (!fs::exists(j, ec)) return 0;
    try {
      return wandrec::daemon::read_journal(j).samples.size();
    } catch (const std::exception&) {
      return 0;
    }
  };
  auto outbox_jobs = [&](const std::string& id) {
    std::vector<fs::path> jobs;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir / "spool/outbox", ec)) {
      const std::string n = e.path().filename();
      if (e.is_regular_file(ec) && n.find("+" + id + "+") != std::string::npos)
        jobs.push_back(e.path());
    }
    return jobs;
  };
  // Polls every 2 ms (the processing phase is short).
  auto poll = [](const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (pred()) return true;
      std::this_thread::sleep_for(2ms);
    }
    return pred();
  };

  std::map<std::string, std::size_t> seen_samples;  // take -> most samples seen in its journal
  std::map<std::string, int> kills_in;              // phase -> SIGKILLs
  std::string full_disk_take, corrupt_take, corrupt_name;
  constexpr int kCycles = 21;
  const int full_disk_cycle = uniform(3, 8), corrupt_cycle = uniform(10, 15);
  int receiver_kills = 0, receiver_stops = 0;
  for (int cycle = 0; cycle < kCycles; ++cycle) {
    const auto before = session_ids();
    auto d = daemon(cycle == full_disk_cycle ? dir / "long.toml" : config,
                    "daemon" + std::to_string(cycle) + ".log", false);
    std::string take;
    auto new_take = [&] {
      for (const auto& id : session_ids())
        if (!before.count(id)) take = id;
      return !take.empty();
    };
    // The receiver's fault for this cycle, at a random moment of it.
    const int fault = cycle == corrupt_cycle ? 3 : uniform(0, 3);  // 1 kill, 2 stop, 3 down
    std::thread receiver_fault;
    if (fault == 3) {
      recv.reset();  // down for the whole cycle
      ++receiver_kills;
    } else if (fault == 1 || fault == 2) {
      receiver_fault =
          std::thread([&, fault, delay = uniform(0, 2500), pause = uniform(200, 1000)] {
            std::this_thread::sleep_for(std::chrono::milliseconds(delay));
            if (fault == 1) {
              recv->signal(SIGKILL);
              recv->wait(10s);
              recv = receiver(port, "receiver" + std::to_string(++receivers) + ".log");
              ++receiver_kills;
            } else {
              recv->signal(SIGSTOP);
              std::this_thread::sleep_for(std::chrono::milliseconds(pause));
              recv->signal(SIGCONT);
              ++receiver_stops;
            }
          });
    }
    // 0 record, 1 process, 2 upload; the full disk's take is killed while
    // it still records (its refused samples known only from the journal),
    // the corrupted file's take is queued by then.
    int phase = cycle % 3;
    if (cycle == full_disk_cycle) phase = 0;
    if (cycle == corrupt_cycle) phase = 2;
    ASSERT_TRUE(poll(new_take, 30s)) << "cycle " << cycle << ": no take\n" << d->log_text();
    if (cycle == full_disk_cycle) {
      ASSERT_TRUE(poll([&] { return journal_samples(take) >= 5; }, 30s)) << d->log_text();
      const std::size_t filled = tmpfs.fill(dir / "spool/filler");
      const bool refused =
          poll([&] { return d->log_text().find("journal write failed") != std::string::npos; }, 5s);
      std::this_thread::sleep_for(300ms);
      fs::remove(dir / "spool/filler");
      std::printf("cycle %d: spool full (%zu bytes of filler) during take %s\n", cycle, filled,
                  take.c_str());
      EXPECT_TRUE(refused) << "the full disk refused no journal write\n" << d->log_text();
      full_disk_take = take;
    }
    if (phase == 0) {
      std::size_t k = static_cast<std::size_t>(uniform(1, 50));
      if (cycle == full_disk_cycle) k = journal_samples(take) + 5;  // recorded again after it
      ASSERT_TRUE(poll([&] { return journal_samples(take) >= k; }, 30s)) << d->log_text();
    } else if (phase == 1) {
      ASSERT_TRUE(poll(
          [&] {
            const std::string st = status_of(take);
            // (or already past it: the 2 ms polls may miss a short phase)
            return st == "recorded" || st == "processing" || st == "processed" ||
                   st == "incomplete" || st == "uploaded";
          },
          30s))
          << d->log_text();
      std::this_thread::sleep_for(std::chrono::milliseconds(uniform(0, 20)));
    } else {
      ASSERT_TRUE(poll(
          [&] {
            const std::string st = status_of(take);
            return st == "processed" || st == "incomplete" || st == "uploaded";
          },
          30s))
          << d->log_text();
      std::this_thread::sleep_for(std::chrono::milliseconds(uniform(0, 40)));
    }
    const std::string at_kill = status_of(take);
    const bool queued = !outbox_jobs(take).empty();
    d->signal(SIGKILL);
    ASSERT_EQ(d->wait(10s), 128 + SIGKILL);
    ++kills_in[at_kill == "recording"                             ? "record"
               : at_kill == "recorded" || at_kill == "processing" ? "process"
               : queued                                           ? "upload"
                                                                  : "after upload"];
    if (receiver_fault.joinable()) receiver_fault.join();
    for (const auto& id : session_ids())
      seen_samples[id] = std::max(seen_samples[id], journal_samples(id));
    if (cycle == corrupt_cycle) {
      // The receiver is down: the take's files wait in the outbox. One
      // byte of one of them changes on disk.
      const auto jobs = outbox_jobs(take);
      if (!jobs.empty()) {
        const fs::path job = jobs[static_cast<std::size_t>(uniform(0, int(jobs.size()) - 1))];
        std::string bytes = read_file(job);
        bytes[bytes.size() - 1 - static_cast<std::size_t>(uniform(0, 20))] ^= 0x04;
        write_file(job, bytes);
        corrupt_take = take;
        corrupt_name = job.filename().string().substr(job.filename().string().rfind('+') + 1);
        std::printf("cycle %d: corrupted the queued %s of take %s\n", cycle, corrupt_name.c_str(),
                    take.c_str());
      }
    }
    if (!recv) recv = receiver(port, "receiver" + std::to_string(++receivers) + ".log");
  }
  for (const auto& [phase, n] : kills_in) std::printf("SIGKILLs %s: %d\n", phase.c_str(), n);
  std::printf("receiver: %d kills, %d stops\n", receiver_kills, receiver_stops);
  EXPECT_GE(kills_in["record"], 5);
  EXPECT_GE(kills_in["process"] + kills_in["upload"], 5);
  EXPECT_FALSE(corrupt_take.empty()) << "no queued file to corrupt";
  EXPECT_FALSE(full_disk_take.empty());

  // The clean run: no new take, everything settled, then --once ends it.
  write_file(dir / "events.csv", "t,button,action\n");
  auto last = daemon(config, "daemon-final.log");
  const auto rc = last->wait(120s);
  ASSERT_TRUE(rc.has_value()) << last->log_text();

  const auto ids = session_ids();
  EXPECT_LE(ids.size(), static_cast<std::size_t>(kCycles)) << "at most one take per start";
  std::size_t not_uploaded = 0;
  for (const auto& [id, samples] : seen_samples) {
    if (samples == 0) continue;  // killed before its first sample: nothing to keep
    SCOPED_TRACE("take " + id);
    ASSERT_TRUE(ids.count(id)) << "a take with " << samples << " journaled samples is gone";
    const auto s = nlohmann::json::parse(read_file(sessions_dir / id / "session.json"));
    const std::string status = s.value("status", "");
    // Nothing journaled is lost, and every loss is counted and named.
    EXPECT_GE(s.value("samples", 0u), samples) << s.dump(2);
    if (samples < 2 && status == "empty") continue;  // killed after one sample: no curve
    const std::size_t lost = s.value("samples_lost", 0u);
    if (s.value("samples_unwritten", 0u) > 0 || lost > 0) {
      EXPECT_EQ(status, "incomplete") << s.dump(2);
      EXPECT_FALSE(s["warnings"].empty()) << s.dump(2);
    }
    if (id == full_disk_take) {
      EXPECT_EQ(status, "incomplete") << s.dump(2);
      EXPECT_GE(lost, 1u) << s.dump(2);
    }
    if (id == corrupt_take) {
      EXPECT_EQ(status, "upload-failed") << s.dump(2);
      EXPECT_NE(s.value("upload_rejected", nlohmann::json::object())
                    .value(corrupt_name, "")
                    .find("corrupt"),
                std::string::npos)
          << s.dump(2);
      EXPECT_FALSE(fs::exists(dir / "received/chain-wand" / id / corrupt_name))
          << "the corrupted copy was sent";
    } else {
      EXPECT_TRUE(status == "uploaded" || status == "incomplete") << s.dump(2);
    }
    not_uploaded += status != "uploaded";
    // Every file of the take arrived once, byte for byte.
    std::size_t stored = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir / "received/chain-wand" / id, ec))
      stored += e.is_regular_file() && e.path().filename().string()[0] != '.';
    const auto files = s.value("files", nlohmann::json::array());
    EXPECT_GE(files.size(), 3u) << s.dump(2);
    EXPECT_EQ(stored, files.size() - (id == corrupt_take ? 1 : 0)) << "each file stored once";
    for (const auto& f : files) {
      const std::string name = f;
      if (id == corrupt_take && name == corrupt_name) continue;
      EXPECT_EQ(read_file(dir / "received/chain-wand" / id / name),
                read_file(sessions_dir / id / "out" / name))
          << name;
    }
  }
  // The receiver holds no take the spool does not.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir / "received/chain-wand", ec)) {
    const std::string id = e.path().filename();
    EXPECT_TRUE(id[0] == '.' || ids.count(id)) << "received a take the spool lacks: " << id;
  }
  // --once reports what its own run met (exit 1 for a take it found
  // incomplete or a file rejected); the earlier runs were killed.
  EXPECT_TRUE(rc == 0 || rc == 1) << last->log_text();
  std::printf("%zu takes, %zu not uploaded (incomplete or upload-failed)\n", ids.size(),
              not_uploaded);
}
}  // namespace
