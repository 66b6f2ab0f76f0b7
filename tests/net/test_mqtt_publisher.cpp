// SPDX-License-Identifier: MIT
// MqttPublisher against a real mosquitto on loopback: retained QoS 1
// messages reach a subscriber that comes later, byte for byte; a publish
// while the broker is down waits for the reconnect and is delivered; no
// broker, bad topics and empty payloads give errors that name them.
#include <gtest/gtest.h>
#include <mosquitto.h>

#include <chrono>
#include <map>
#include <string>
#include <thread>

#include "daemon/net/mqtt_publisher.hpp"
#include "tests/net/mosquitto_broker.hpp"
#include "tests/net/net_test_util.hpp"

namespace wandrec::net {
namespace {

using namespace std::chrono_literals;
using test::MosquittoBroker;
using test::TempDir;

struct Received {
  std::string payload;
  int qos = -1;
  bool retain = false;
  int count = 0;  // how often this topic arrived
};

// Subscribes to `filter` at QoS 1 and collects what arrives (retained
// messages first) until `topics` distinct topics came or `timeout` passed.
std::map<std::string, Received> collect(std::uint16_t port, const std::string& filter,
                                        std::size_t topics, std::chrono::milliseconds timeout) {
  struct Context {
    std::string filter;
    std::map<std::string, Received> got;
  } ctx{filter, {}};
  mosquitto_lib_init();
  mosquitto* sub = mosquitto_new(nullptr, true, &ctx);
  if (!sub) throw std::runtime_error("mosquitto_new failed");
  mosquitto_connect_callback_set(sub, [](mosquitto* m, void* self, int rc) {
    if (rc == 0) mosquitto_subscribe(m, nullptr, static_cast<Context*>(self)->filter.c_str(), 1);
  });
  mosquitto_message_callback_set(sub, [](mosquitto*, void* self, const mosquitto_message* msg) {
    Received& r = static_cast<Context*>(self)->got[msg->topic];
    r.payload.assign(static_cast<const char*>(msg->payload),
                     static_cast<std::size_t>(msg->payloadlen));
    r.qos = msg->qos;
    r.retain = msg->retain;
    ++r.count;
  });
  if (mosquitto_connect(sub, "127.0.0.1", port, 30) != MOSQ_ERR_SUCCESS) {
    mosquitto_destroy(sub);
    throw std::runtime_error("subscriber cannot connect to port " + std::to_string(port));
  }
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (ctx.got.size() < topics && std::chrono::steady_clock::now() < until) {
    mosquitto_loop(sub, 50, 1);
  }
  // a little longer: a duplicate of a topic would show in its count
  const auto linger = std::chrono::steady_clock::now() + 200ms;
  while (std::chrono::steady_clock::now() < linger) mosquitto_loop(sub, 50, 1);
  mosquitto_disconnect(sub);
  mosquitto_destroy(sub);
  return ctx.got;
}

MqttOptions options_for(const MosquittoBroker& broker) {
  MqttOptions o;
  o.host = "127.0.0.1";
  o.port = broker.port();
  o.reconnect_min = 1s;
  o.reconnect_max = 2s;
  o.publish_timeout = 10s;
  return o;
}

TEST(MqttPublisher, RetainedQos1MessagesReachALaterSubscriberByteForByte) {
  TempDir dir("mqtt-retained");
  MosquittoBroker broker(dir.path);
  const std::string take =
      test::pattern(std::size_t{300} * 1024, 7);  // every byte value, NULs included
  const std::string summary = R"({"name":"take","keyframes":12})";
  {
    MqttPublisher pub(options_for(broker));
    pub.publish_retained("wandrec/takes/wand1/s1/take.glb", take);
    pub.publish_retained("wandrec/takes/wand1/s1", summary);
    pub.publish_retained("wandrec/takes/wand1/s1", summary + " ");  // replaces the retained one
    EXPECT_TRUE(pub.connected());
    EXPECT_EQ(pub.connections(), 1u);
    EXPECT_EQ(pub.resends(), 0u);
  }
  const auto got = collect(broker.port(), "wandrec/takes/#", 2, 5s);
  ASSERT_EQ(got.size(), 2u);
  const Received& file = got.at("wandrec/takes/wand1/s1/take.glb");
  EXPECT_EQ(file.payload.size(), take.size());
  EXPECT_TRUE(file.payload == take);
  EXPECT_TRUE(file.retain);
  EXPECT_EQ(file.qos, 1);
  EXPECT_EQ(file.count, 1);
  const Received& sum = got.at("wandrec/takes/wand1/s1");
  EXPECT_EQ(sum.payload, summary + " ");
  EXPECT_TRUE(sum.retain);
  EXPECT_EQ(sum.count, 1);
}

TEST(MqttPublisher, PublishWhileTheBrokerIsDownIsDeliveredAfterItsRestart) {
  TempDir dir("mqtt-restart");
  MosquittoBroker broker(dir.path);
  MqttPublisher pub(options_for(broker));
  pub.publish_retained("wandrec/t/before", "one");
  broker.stop();
  // the loss is noticed, then the publish waits for the reconnect
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (pub.connected() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(10ms);
  }
  ASSERT_FALSE(pub.connected());
  std::thread restarter([&] {
    std::this_thread::sleep_for(500ms);
    broker.start();
  });
  const auto t0 = std::chrono::steady_clock::now();
  pub.publish_retained("wandrec/t/after", "two");
  const auto waited = std::chrono::steady_clock::now() - t0;
  restarter.join();
  EXPECT_GE(waited, 500ms);  // it could only be acknowledged by the restarted broker
  EXPECT_EQ(pub.connections(), 2u);
  const auto got = collect(broker.port(), "wandrec/t/#", 2, 5s);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got.at("wandrec/t/before").payload, "one");  // kept by the broker's persistence
  EXPECT_EQ(got.at("wandrec/t/after").payload, "two");
  EXPECT_TRUE(got.at("wandrec/t/after").retain);
}

TEST(MqttPublisher, NoBrokerTimesOutNamingIt) {
  TempDir dir("mqtt-none");
  std::uint16_t port = 0;
  {
    MosquittoBroker broker(dir.path);
    port = broker.port();
  }  // stopped: nothing listens there now
  MqttOptions o;
  o.port = port;
  o.publish_timeout = 300ms;
  MqttPublisher pub(o);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    pub.publish_retained("wandrec/t", "x");
    FAIL() << "publish without a broker returned";
  } catch (const MqttError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("127.0.0.1:" + std::to_string(port)), std::string::npos) << what;
    EXPECT_NE(what.find("not connected"), std::string::npos) << what;
    EXPECT_NE(what.find("\"wandrec/t\""), std::string::npos) << what;
  }
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(waited, 300ms);
  EXPECT_LT(waited, 3s);
  EXPECT_EQ(pub.connections(), 0u);
}

TEST(MqttPublisher, TopicsWithWildcardsAndEmptyPayloadsAreRefused) {
  TempDir dir("mqtt-topics");
  MosquittoBroker broker(dir.path);
  MqttPublisher pub(options_for(broker));
  const std::string topics[] = {"wandrec/+/x", "wandrec/#", "", std::string("a\xff", 2)};
  for (const std::string& topic : topics) {
    try {
      pub.publish_retained(topic, "x");
      ADD_FAILURE() << "topic \"" << topic << "\" was accepted";
    } catch (const MqttError& e) {
      EXPECT_NE(std::string(e.what()).find("\"" + topic + "\""), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(pub.publish_retained("wandrec/t", ""), MqttError);
  // nothing reached the broker
  EXPECT_TRUE(collect(broker.port(), "#", 1, 500ms).empty());
}

}  // namespace
}  // namespace wandrec::net
