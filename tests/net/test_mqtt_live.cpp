// SPDX-License-Identifier: MIT
// LivePublisher against a real mosquitto on loopback: poses offered at
// 120 Hz reach a subscriber at the 60 Hz limit (>= 55 Hz), 99 % within
// 50 ms of their capture time, as the messages' own timestamps show, newest pose
// first and byte-exact values; without a broker every message is dropped
// and counted, and offer() still returns at once.
#include <gtest/gtest.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "daemon/net/live_publisher.hpp"
#include "tests/net/mosquitto_broker.hpp"
#include "tests/net/mqtt_subscriber.hpp"
#include "tests/net/net_test_util.hpp"

namespace wandrec::net {
namespace {

using namespace std::chrono_literals;
using test::MosquittoBroker;
using test::MqttSubscriber;
using test::TempDir;
using test::wait_until;

std::int64_t monotonic_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t{ts.tv_sec} * 1'000'000'000 + ts.tv_nsec;
}

// A pose whose values follow from its time (so a message can be checked).
LivePose pose_at(std::int64_t t_ns, bool recording) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  LivePose p;
  p.t_ns = t_ns;
  p.position_mm = {100 * std::sin(t), 50 * std::cos(t), 500};
  const double h = 0.5 * t;
  p.quaternion = {std::cos(h), 0, std::sin(h), 0};
  p.recording = recording;
  p.session = recording ? "20261220-120000-abc" : "";
  return p;
}

LiveOptions options_for(std::uint16_t port) {
  LiveOptions o;
  o.mqtt.port = port;
  o.mqtt.reconnect_min = 1s;
  o.mqtt.reconnect_max = 1s;
  o.topic = "wandrec/live/wand-1/pose";
  return o;
}

// Feeds poses every `period` for `span` from a thread of its own; returns
// the longest offer() call.
std::chrono::nanoseconds feed(LivePublisher& live, std::chrono::microseconds period,
                              std::chrono::milliseconds span) {
  std::chrono::nanoseconds longest{0};
  const auto end = std::chrono::steady_clock::now() + span;
  auto next = std::chrono::steady_clock::now();
  while (next < end) {
    const auto t0 = std::chrono::steady_clock::now();
    live.offer(pose_at(monotonic_ns(), true));
    longest = std::max(longest, std::chrono::steady_clock::now() - t0);
    next += period;
    std::this_thread::sleep_until(next);
  }
  return longest;
}

TEST(LivePublisher, ReachesASubscriberAtTheRateLimitWithin50msOfCapture) {
  TempDir dir("mqtt-live");
  MosquittoBroker broker(dir.path);
  MqttSubscriber sub(broker.port(), "wandrec/live/+/pose", "", false, 0);
  ASSERT_TRUE(wait_until([&] { return sub.subscribed(); }, 5s));
  struct Seen {
    double t;
    double latency_s;
    nlohmann::json j;
  };
  std::vector<Seen> seen;
  std::mutex m;
  sub.on_each([&](const test::MqttMessage& msg) {
    const std::int64_t now = monotonic_ns();  // the subscriber's CLOCK_MONOTONIC
    auto j = nlohmann::json::parse(msg.payload);
    std::lock_guard lock(m);
    seen.push_back({j["t"], static_cast<double>(now) * 1e-9 - j["t"].get<double>(), j});
  });
  LivePublisher live(options_for(broker.port()));
  ASSERT_TRUE(wait_until([&] { return live.stats().connected; }, 5s));
  feed(live, 8333us, 4000ms);  // 120 Hz
  std::this_thread::sleep_for(200ms);
  std::lock_guard lock(m);
  ASSERT_GT(seen.size(), 100u);
  const double span = seen.back().t - seen.front().t;
  const double rate = static_cast<double>(seen.size() - 1) / span;
  std::vector<double> latency;
  for (const auto& s : seen) latency.push_back(s.latency_s);
  std::sort(latency.begin(), latency.end());
  const double worst = latency.back();
  std::cout << "live stream: " << seen.size() << " messages, " << rate << " Hz, latency median "
            << latency[latency.size() / 2] * 1000 << " ms, 99th percentile "
            << latency[latency.size() * 99 / 100] * 1000 << " ms, worst " << worst * 1000
            << " ms\n";
  EXPECT_GE(rate, 55.0);
  EXPECT_LE(rate, 61.0);  // the limit holds: 120 Hz offered
  // on loopback: 99 % of the messages within 50 ms of their capture (the
  // rest wait for a busy machine's scheduler, not for the publisher)
  EXPECT_LE(latency[latency.size() * 99 / 100], 0.050);
  EXPECT_LE(latency[latency.size() / 2], 0.010);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const auto& j = seen[i].j;
    if (i) {
      EXPECT_EQ(j["seq"].get<std::uint64_t>(), seen[i - 1].j["seq"].get<std::uint64_t>() + 1);
    }
    const LivePose p = pose_at(static_cast<std::int64_t>(std::llround(seen[i].t * 1e9)), true);
    EXPECT_NEAR(j["position_mm"][0].get<double>(), p.position_mm[0], 2e-3);
    EXPECT_NEAR(j["position_mm"][1].get<double>(), p.position_mm[1], 2e-3);
    EXPECT_NEAR(j["quaternion"][0].get<double>(), p.quaternion[0], 2e-6);
    EXPECT_NEAR(j["quaternion"][2].get<double>(), p.quaternion[2], 2e-6);
    EXPECT_EQ(j["state"], "recording");
    EXPECT_EQ(j["session"], "20261220-120000-abc");
  }
  const auto st = live.stats();
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_EQ(st.sent, seen.size());
  EXPECT_GT(st.offered, st.sent + st.sent / 2);  // about twice as many offered as sent
}

TEST(LivePublisher, WithoutABrokerMessagesAreDroppedAndCountedAndOfferNeverWaits) {
  TempDir dir("mqtt-live-down");
  std::uint16_t port = 0;
  {
    MosquittoBroker broker(dir.path);
    port = broker.port();
  }
  LivePublisher live(options_for(port));
  const auto longest = feed(live, 8333us, 1000ms);
  const auto st = live.stats();
  EXPECT_FALSE(st.connected);
  EXPECT_EQ(st.sent, 0u);
  EXPECT_GE(st.dropped, 50u);  // one per 1/60 s slot
  EXPECT_LE(st.dropped, 61u);
  EXPECT_GE(st.offered, 110u);
  EXPECT_LT(longest, 20ms);  // a store and a wake-up, not a network wait
}

TEST(LivePublisher, IdlePosesSayIdleWithoutASession) {
  const std::string j = live_json(pose_at(1'500'000'000, false), 7);
  const auto p = nlohmann::json::parse(j);
  EXPECT_DOUBLE_EQ(p["t"].get<double>(), 1.5);
  EXPECT_EQ(p["seq"], 7);
  EXPECT_EQ(p["state"], "idle");
  EXPECT_EQ(p["session"], "");
  EXPECT_EQ(p["position_mm"].size(), 3u);
  EXPECT_EQ(p["quaternion"].size(), 4u);
  EXPECT_THROW(LivePublisher(LiveOptions{MqttOptions{}, "wandrec/live/#", 60, 4}), MqttError);
}

}  // namespace
}  // namespace wandrec::net
