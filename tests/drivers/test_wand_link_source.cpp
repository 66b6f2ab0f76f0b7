// SPDX-License-Identifier: MIT
// WandLinkEventSource over a pseudo-terminal: the test holds the master side
// (the "wand"), the source opens the slave by path like a serial device.
// Covers delivery, a silent peer and a vanished peer (master closed).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "drivers/serial/wand_link_source.hpp"

using namespace wandrec::drivers;
using namespace std::chrono_literals;

namespace {

struct Pty {
  int master = -1;
  std::string slave;
  Pty() {
    master = ::posix_openpt(O_RDWR | O_NOCTTY);
    if (master >= 0 && ::grantpt(master) == 0 && ::unlockpt(master) == 0) slave = ::ptsname(master);
  }
  ~Pty() { close(); }
  void close() {
    if (master >= 0) ::close(master);
    master = -1;
  }
  void write(const std::string& s) const {
    ASSERT_EQ(::write(master, s.data(), s.size()), static_cast<ssize_t>(s.size()));
  }
};

class CollectingSink : public EventSink {
 public:
  void push_event(const ButtonEvent& e) override {
    std::lock_guard lock(m);
    events.push_back(e);
  }
  std::size_t size() {
    std::lock_guard lock(m);
    return events.size();
  }
  std::mutex m;
  std::vector<ButtonEvent> events;
};

// Waits (bounded) until `cond` holds; the bound only stops a hung test.
bool eventually(const std::function<bool()>& cond) {
  for (int i = 0; i < 500; ++i) {
    if (cond()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return cond();
}

SerialOptions options_for(const Pty& pty) {
  SerialOptions o;
  o.port = pty.slave;
  o.silence_ms = 100;
  o.reopen_min_ms = 5;
  o.reopen_max_ms = 20;
  return o;
}

}  // namespace

TEST(WandLinkSource, DeliversButtonsAndImuAndCountsBadLines) {
  Pty pty;
  ASSERT_FALSE(pty.slave.empty());
  SerialOptions o = options_for(pty);
  std::mutex imu_m;
  std::vector<ImuOrientation> imu;
  o.on_imu = [&](const ImuOrientation& q) {
    std::lock_guard lock(imu_m);
    imu.push_back(q);
  };
  auto src = make_fd_wand_link_source(o);
  CollectingSink sink;
  src->start(sink);
  ASSERT_TRUE(eventually([&] { return src->stats().connected; }));
  pty.write(wand_link_line("BTN,record,press") + "garbage" + wand_link_line("IMU,0,1,0,0") +
            "$HB,3*00\r\n" + wand_link_line("BTN,record,release"));
  ASSERT_TRUE(eventually([&] { return sink.size() == 2; }));
  src->stop();
  auto s = src->stats();
  EXPECT_EQ(sink.events[0].action, ButtonAction::Press);
  EXPECT_EQ(sink.events[1].action, ButtonAction::Release);
  EXPECT_EQ(sink.events[0].button, "record");
  EXPECT_LE(sink.events[0].timestamp_ns, sink.events[1].timestamp_ns);
  ASSERT_EQ(imu.size(), 1u);
  EXPECT_DOUBLE_EQ(imu[0].qx, 1.0);
  EXPECT_EQ(s.parser.garbage_bytes, 7u);
  EXPECT_EQ(s.parser.bad_checksum, 1u);
  EXPECT_EQ(s.button_events, 2u);
  EXPECT_EQ(s.imu_samples, 1u);
}

TEST(WandLinkSource, SilentPeerCountedOnceThenRecovers) {
  Pty pty;
  ASSERT_FALSE(pty.slave.empty());
  auto src = make_fd_wand_link_source(options_for(pty));
  CollectingSink sink;
  src->start(sink);
  ASSERT_TRUE(eventually([&] { return src->stats().silent; }));
  EXPECT_EQ(src->stats().silences, 1u);
  EXPECT_TRUE(src->stats().connected);
  pty.write(wand_link_line("HB,1"));
  ASSERT_TRUE(eventually([&] { return !src->stats().silent; }));
  EXPECT_EQ(src->stats().heartbeats, 1u);
  EXPECT_EQ(src->stats().disconnects, 0u);
  src->stop();
}

TEST(WandLinkSource, VanishedPeerReleasesHeldButtonAndRetries) {
  Pty pty;
  ASSERT_FALSE(pty.slave.empty());
  auto src = make_fd_wand_link_source(options_for(pty));
  CollectingSink sink;
  src->start(sink);
  ASSERT_TRUE(eventually([&] { return src->stats().connected; }));
  pty.write(wand_link_line("BTN,record,press") + "$BTN,rec");  // unfinished line
  ASSERT_TRUE(eventually([&] { return sink.size() == 1; }));
  pty.close();  // the peer vanishes: slave reads hang up, the pts node goes away
  ASSERT_TRUE(eventually([&] { return sink.size() == 2 && !src->stats().connected; }));
  // Reopening a vanished pty fails; the source keeps retrying with backoff.
  ASSERT_TRUE(eventually([&] { return src->stats().open_failures >= 2; }));
  src->stop();
  auto s = src->stats();
  EXPECT_EQ(s.disconnects, 1u);
  EXPECT_EQ(s.parser.partial_lines, 1u);
  EXPECT_EQ(sink.events[1].button, "record");
  EXPECT_EQ(sink.events[1].action, ButtonAction::Release);
  EXPECT_FALSE(s.last_error.empty());
}

TEST(WandLinkSource, MissingPortIsRetriedNotFatal) {
  SerialOptions o;
  o.port = "/nonexistent/tty";
  o.reopen_min_ms = 1;
  o.reopen_max_ms = 2;
  auto src = make_fd_wand_link_source(o);
  CollectingSink sink;
  src->start(sink);
  ASSERT_TRUE(eventually([&] { return src->stats().open_failures >= 3; }));
  src->stop();
  EXPECT_NE(src->stats().last_error.find("/nonexistent/tty"), std::string::npos);
  EXPECT_EQ(sink.size(), 0u);
}
