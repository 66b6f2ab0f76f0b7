// SPDX-License-Identifier: MIT
// HIL probe, serial group: runs inside the guest. The host's serial_peer.py
// sends a wand-link stream into the guest's 16550 UART (/dev/ttyS1); this
// reads it through libserialport (SerialPort + WandLinkEventSource, the
// daemon's serial path) and checks the decoded events and every counter
// against the peer's expected.json. The tests share one source and run in
// order (the peer sends once).
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

#include "tests/hil/hil_util.hpp"

#ifdef HIL_HAVE_SERIALPORT
#include "drivers/serial/serial_port.hpp"
#define HIL_SERIAL 1
#endif

namespace {

using namespace std::chrono_literals;
using wandrec::drivers::ButtonAction;

#ifdef HIL_SERIAL
struct Link {
  wandrec::hil::EventCollector events;
  std::mutex imu_mutex;
  std::vector<wandrec::drivers::ImuOrientation> imu;
  std::unique_ptr<wandrec::drivers::WandLinkEventSource> source;
  nlohmann::json expected;
  bool stream_complete = false;
};
Link* link = nullptr;
#endif

class SerialLink : public ::testing::Test {
 protected:
#ifdef HIL_SERIAL
  static void SetUpTestSuite() {
    const auto port = wandrec::hil::env("WANDREC_HIL_SERIAL_PORT");
    if (!port) return;
    link = new Link;
    wandrec::drivers::SerialOptions o;
    o.port = *port;
    o.baud = 115200;
    o.silence_ms = 400;
    o.on_imu = [](const wandrec::drivers::ImuOrientation& q) {
      std::lock_guard lock(link->imu_mutex);
      link->imu.push_back(q);
    };
    link->source = wandrec::drivers::make_serial_event_source(o);
    link->source->start(link->events);
    if (wandrec::hil::wait_until([] { return link->source->stats().connected; }, 10s)) {
      wandrec::hil::touch_result("serial.ready");
      link->stream_complete = link->events.wait_for("cancel", ButtonAction::Release, 60s);
      link->expected = nlohmann::json::parse(
          wandrec::hil::read_file(wandrec::hil::results_dir() + "/expected.json"));
    }
  }
  static void TearDownTestSuite() {
    if (link == nullptr) return;
    link->source->stop();
    delete link;
    link = nullptr;
  }
  void SetUp() override {
    if (link == nullptr) GTEST_SKIP() << "WANDREC_HIL_SERIAL_PORT not set: not in the HIL guest";
    ASSERT_TRUE(link->source->stats().connected)
        << "libserialport did not open the UART: " << link->source->stats().last_error;
    ASSERT_TRUE(link->stream_complete)
        << "the end marker (cancel release) never arrived; stats: lines_ok="
        << link->source->stats().parser.lines_ok << " bytes=" << link->source->stats().parser.bytes
        << " last_error=" << link->source->stats().last_error;
  }
#else
  void SetUp() override {
    GTEST_SKIP() << "wandrec_serial built without libserialport (WANDREC_WITH_SERIALPORT=OFF)";
  }
#endif
};

TEST_F(SerialLink, ButtonEventsArriveInOrderWithIncreasingTimestamps) {
#ifdef HIL_SERIAL
  const auto got = link->events.events();
  const auto& want = link->expected["events"];
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].button, want[i][0].get<std::string>()) << "event " << i;
    EXPECT_EQ(got[i].action == ButtonAction::Press ? "press" : "release",
              want[i][1].get<std::string>())
        << "event " << i;
    if (i > 0) {
      EXPECT_GE(got[i].timestamp_ns, got[i - 1].timestamp_ns) << "event " << i;
    }
  }
  EXPECT_GT(got.front().timestamp_ns, 0);
  EXPECT_LE(got.back().timestamp_ns, wandrec::hil::now_ns());
#endif
}

TEST_F(SerialLink, ImuOrientationsDecoded) {
#ifdef HIL_SERIAL
  std::lock_guard lock(link->imu_mutex);
  const auto& want = link->expected["imu"];
  ASSERT_EQ(link->imu.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_NEAR(link->imu[i].qw, want[i][0].get<double>(), 1e-12);
    EXPECT_NEAR(link->imu[i].qx, want[i][1].get<double>(), 1e-12);
    EXPECT_NEAR(link->imu[i].qy, want[i][2].get<double>(), 1e-12);
    EXPECT_NEAR(link->imu[i].qz, want[i][3].get<double>(), 1e-12);
  }
#endif
}

TEST_F(SerialLink, EveryByteAndEveryBadLineCounted) {
#ifdef HIL_SERIAL
  const auto s = link->source->stats();
  const auto& e = link->expected;
  EXPECT_EQ(s.parser.bytes, e["bytes"].get<std::uint64_t>()) << "bytes lost or duplicated";
  EXPECT_EQ(s.parser.lines_ok, e["lines_ok"].get<std::uint64_t>());
  EXPECT_EQ(s.parser.garbage_bytes, e["garbage_bytes"].get<std::uint64_t>());
  EXPECT_EQ(s.parser.partial_lines, e["partial_lines"].get<std::uint64_t>());
  EXPECT_EQ(s.parser.overlong_lines, e["overlong_lines"].get<std::uint64_t>());
  EXPECT_EQ(s.parser.bad_checksum, e["bad_checksum"].get<std::uint64_t>());
  EXPECT_EQ(s.parser.malformed, e["malformed"].get<std::uint64_t>());
  EXPECT_EQ(s.parser.unknown_type, e["unknown_type"].get<std::uint64_t>());
  EXPECT_EQ(s.parser.heartbeat_gaps, e["heartbeat_gaps"].get<std::uint64_t>());
  EXPECT_EQ(s.heartbeats, e["heartbeats"].get<std::uint64_t>());
  EXPECT_EQ(s.imu_samples, e["imu"].size());
  EXPECT_EQ(s.button_events, e["events"].size());
  EXPECT_EQ(s.disconnects, 0u);
#endif
}

TEST_F(SerialLink, SilenceReportedThenClearedByHeartbeats) {
#ifdef HIL_SERIAL
  // the peer is quiet now; silence_ms is 400
  ASSERT_TRUE(wandrec::hil::wait_until([] { return link->source->stats().silent; }, 5s))
      << "a port without valid lines for 400 ms was not reported silent";
  EXPECT_GE(link->source->stats().silences, 1u);
  wandrec::hil::touch_result("silent.seen");  // the peer now sends heartbeats
  EXPECT_TRUE(wandrec::hil::wait_until([] { return !link->source->stats().silent; }, 10s))
      << "heartbeats after the silence did not clear it";
  EXPECT_TRUE(link->source->stats().connected);
  wandrec::hil::touch_result("alive.seen");
#endif
}

}  // namespace
