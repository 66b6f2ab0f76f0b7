// SPDX-License-Identifier: MIT
// TakePublisher against a real mosquitto on loopback: takes stored while
// the broker is down are published once it is up, files before their
// summary, byte for byte, with the summary listing each file's SHA-256; a
// restarted publisher sends nothing it sent before; a file arriving later
// is published with a new summary that lists it; a line of the published
// list cut by a crash is sent again.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "daemon/net/protocol.hpp"
#include "daemon/net/take_publisher.hpp"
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
namespace fs = std::filesystem;

void put(const fs::path& dir, const std::string& client, const std::string& session,
         const std::string& name, const std::string& content) {
  fs::create_directories(dir / client / session);
  test::write_file(dir / client / session / name, content);
}

TakePublisherConfig config_for(const fs::path& dir, std::uint16_t port) {
  TakePublisherConfig c;
  c.dir = dir;
  c.mqtt.port = port;
  c.mqtt.reconnect_min = 1s;
  c.mqtt.reconnect_max = 1s;
  c.mqtt.publish_timeout = 500ms;
  c.settle = 300ms;
  c.retry = 200ms;
  // facts from a file named *.facts: "name keyframes duration"
  c.describe = [](const std::string& name, std::string_view content) -> std::optional<TakeFacts> {
    if (!name.ends_with(".facts")) return std::nullopt;
    std::istringstream in{std::string(content)};
    TakeFacts f;
    in >> f.name >> f.keyframes >> f.duration;
    return f;
  };
  return c;
}

// Messages by topic.
std::map<std::string, std::vector<std::string>> by_topic(const MqttSubscriber& sub) {
  std::map<std::string, std::vector<std::string>> out;
  for (const auto& m : sub.messages()) out[m.topic].push_back(m.payload);
  return out;
}

TEST(TakePublisher, TakesStoredWhileTheBrokerIsDownArePublishedOnceItIsUpAndNeverAgain) {
  TempDir tmp("mqtt-takes");
  const fs::path store = tmp.path / "store";
  fs::create_directories(tmp.path / "broker");
  MosquittoBroker broker(tmp.path / "broker");
  broker.stop();
  const std::string glb = test::pattern(200 * 1024, 3);
  put(store, "wand-1", "S1", "take.facts", "crescent 12 2.5");
  put(store, "wand-1", "S1", "take.glb", glb);
  put(store, "wand-2", "S2", "take.glb", test::pattern(1000, 4));
  {
    TakePublisher down(config_for(store, broker.port()));
    std::this_thread::sleep_for(1200ms);
    const auto st = down.stats();
    EXPECT_EQ(st.published, 0u);
    EXPECT_GT(st.failures, 0u);
    EXPECT_EQ(st.pending, 2u);
  }  // stopped with both takes pending
  broker.start();
  MqttSubscriber sub(broker.port(), "wandrec/takes/#", "sub-persistent", true);
  ASSERT_TRUE(wait_until([&] { return sub.subscribed(); }, 5s));
  {
    TakePublisher up(config_for(store, broker.port()));
    ASSERT_TRUE(wait_until(
        [&] { return up.stats().takes == 2 && up.stats().pending == 0 && sub.count() >= 5; }, 15s))
        << up.stats().takes << " takes, " << sub.count() << " messages";
    EXPECT_EQ(up.stats().published, 5u);
    EXPECT_EQ(up.stats().pending, 0u);
  }
  std::this_thread::sleep_for(300ms);
  auto got = by_topic(sub);
  ASSERT_EQ(got.size(), 5u);
  for (const auto& [topic, payloads] : got) EXPECT_EQ(payloads.size(), 1u) << topic;
  EXPECT_TRUE(got["wandrec/takes/wand-1/S1/take.glb"].at(0) == glb);
  EXPECT_EQ(got["wandrec/takes/wand-1/S1/take.facts"].at(0), "crescent 12 2.5");
  // files first, then the summary of their session
  const auto msgs = sub.messages();
  std::size_t summary_at = 0, glb_at = 0;
  for (std::size_t i = 0; i < msgs.size(); ++i) {
    if (msgs[i].topic == "wandrec/takes/wand-1/S1") summary_at = i;
    if (msgs[i].topic == "wandrec/takes/wand-1/S1/take.glb") glb_at = i;
  }
  EXPECT_LT(glb_at, summary_at);

  const auto summary = nlohmann::json::parse(got["wandrec/takes/wand-1/S1"].at(0));
  EXPECT_EQ(summary["client"], "wand-1");
  EXPECT_EQ(summary["session"], "S1");
  EXPECT_EQ(summary["name"], "crescent");
  EXPECT_EQ(summary["keyframes"], 12);
  EXPECT_DOUBLE_EQ(summary["duration"].get<double>(), 2.5);
  ASSERT_EQ(summary["files"].size(), 2u);
  for (const auto& f : summary["files"]) {
    const std::string topic = f["topic"];
    ASSERT_EQ(got.count(topic), 1u) << topic;
    EXPECT_EQ(f["sha256"], to_hex(sha256(got[topic].at(0)))) << topic;
    EXPECT_EQ(f["size"], got[topic].at(0).size());
  }
  const auto other = nlohmann::json::parse(got["wandrec/takes/wand-2/S2"].at(0));
  EXPECT_TRUE(other["name"].is_null());
  EXPECT_TRUE(other["keyframes"].is_null());

  {
    // A restart finds everything acknowledged: nothing is sent again. A
    // file stored later is, with a summary that lists it.
    TakePublisher again(config_for(store, broker.port()));
    std::this_thread::sleep_for(1000ms);
    EXPECT_EQ(again.stats().published, 0u);
    EXPECT_EQ(sub.count(), 5u);
    put(store, "wand-2", "S2", "take.facts", "late 3 1");
    again.stored("wand-2", "S2", "take.facts");
    ASSERT_TRUE(wait_until([&] { return again.stats().takes == 1; }, 10s));
    EXPECT_EQ(again.stats().published, 2u);
  }
  std::this_thread::sleep_for(300ms);
  got = by_topic(sub);
  EXPECT_EQ(sub.count(), 7u);
  ASSERT_EQ(got["wandrec/takes/wand-2/S2"].size(), 2u);
  const auto updated = nlohmann::json::parse(got["wandrec/takes/wand-2/S2"].at(1));
  EXPECT_EQ(updated["name"], "late");
  EXPECT_EQ(updated["files"].size(), 2u);
  EXPECT_EQ(got["wandrec/takes/wand-2/S2/take.glb"].size(), 1u);
}

TEST(TakePublisher, SummaryWaitsForTheSessionToSettle) {
  TempDir tmp("mqtt-settle");
  const fs::path store = tmp.path / "store";
  fs::create_directories(store);
  fs::create_directories(tmp.path / "broker");
  MosquittoBroker broker(tmp.path / "broker");
  MqttSubscriber sub(broker.port(), "wandrec/takes/#");
  ASSERT_TRUE(wait_until([&] { return sub.subscribed(); }, 5s));
  TakePublisherConfig c = config_for(store, broker.port());
  c.settle = 800ms;
  TakePublisher pub(c);
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 3; ++i) {  // three files 200 ms apart: one summary, 800 ms after the last
    const std::string name = "f" + std::to_string(i) + ".bin";
    put(store, "w", "S", name, test::pattern(100, static_cast<unsigned>(i)));
    pub.stored("w", "S", name);
    if (i < 2) std::this_thread::sleep_for(200ms);
  }
  const auto last = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_until([&] { return pub.stats().takes == 1; }, 10s));
  std::this_thread::sleep_for(300ms);
  std::size_t summaries = 0;
  for (const auto& m : sub.messages()) {
    if (m.topic != "wandrec/takes/w/S") continue;
    ++summaries;
    EXPECT_GE(m.arrived - last, 750ms);
    EXPECT_EQ(nlohmann::json::parse(m.payload)["files"].size(), 3u);
    EXPECT_EQ(m.qos, 1);
  }
  EXPECT_EQ(summaries, 1u);
  EXPECT_GE(last - t0, 400ms);
  // retained: a subscriber that comes later gets it from the broker
  MqttSubscriber later(broker.port(), "wandrec/takes/w/S");
  ASSERT_TRUE(wait_until([&] { return later.count() == 1; }, 5s));
  EXPECT_TRUE(later.messages().at(0).retain);
}

TEST(TakePublisher, ALineCutByACrashIsSentAgain) {
  TempDir tmp("mqtt-torn");
  const fs::path store = tmp.path / "store";
  fs::create_directories(tmp.path / "broker");
  MosquittoBroker broker(tmp.path / "broker");
  put(store, "w", "S", "a.bin", "alpha");
  {
    TakePublisher pub(config_for(store, broker.port()));
    ASSERT_TRUE(wait_until([&] { return pub.stats().takes == 1; }, 10s));
  }
  const fs::path log =
      store / ".mqtt" / ("127.0.0.1_" + std::to_string(broker.port()) + ".published");
  std::string text = test::read_file(log);
  ASSERT_EQ(std::count(text.begin(), text.end(), '\n'), 2);  // the file, the summary
  test::write_file(log, text.substr(0, text.size() - 5));    // the summary's line cut
  MqttSubscriber sub(broker.port(), "wandrec/takes/w/S");
  ASSERT_TRUE(wait_until([&] { return sub.count() == 1; }, 5s));  // the retained summary
  TakePublisher pub(config_for(store, broker.port()));
  ASSERT_TRUE(wait_until([&] { return pub.stats().takes == 1; }, 10s));
  EXPECT_EQ(pub.stats().published, 1u);  // the summary only, not the file
  EXPECT_EQ(test::read_file(log), text);
}

}  // namespace
}  // namespace wandrec::net
