// SPDX-License-Identifier: MIT
// The broker configuration of docs/deploy.md against a real mosquitto: TLS
// with client certificates from the wandrec PKI (the certificate's name is
// the MQTT user) and per-client ACLs. The receiver publishes takes, a wand
// its own live topic only, an MR client reads everything; a client without
// a certificate is not let in.
#include <gtest/gtest.h>

#include <fstream>
#include <thread>

#include "daemon/net/live_publisher.hpp"
#include "daemon/net/pki.hpp"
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

// docs/deploy.md's acl_file, word for word.
constexpr const char* kAcl =
    R"(# every client with a certificate may read the takes and the live poses
pattern read wandrec/takes/#
pattern read wandrec/live/#
# a wand writes its own live topic only (%u: the CN of its certificate)
pattern write wandrec/live/%u/pose
# the receiver alone writes takes
user receiver
topic write wandrec/takes/#
)";

MqttOptions as(const fs::path& pki, const std::string& name, std::uint16_t port) {
  MqttOptions o;
  o.host = "localhost";  // a name in the broker's certificate
  o.port = port;
  o.ca_file = (pki / "ca.crt").string();
  o.cert_file = (pki / "wands" / name / "wand.crt").string();
  o.key_file = (pki / "wands" / name / "wand.key").string();
  o.reconnect_min = 1s;
  o.reconnect_max = 1s;
  o.publish_timeout = 3s;
  return o;
}

TEST(MqttBrokerConfig, TlsClientCertificatesAndPerClientAcls) {
  TempDir tmp("mqtt-tls");
  const fs::path pki = tmp.path / "pki";
  pki::init(pki);
  for (const char* name : {"receiver", "wand-a", "wand-b", "mr-1"}) pki::enroll(pki, name);
  fs::create_directories(tmp.path / "broker");
  { std::ofstream(tmp.path / "broker" / "acl") << kAcl; }
  const std::string options = "cafile " + (pki / "ca.crt").string() + "\ncertfile " +
                              (pki / "receiver.crt").string() + "\nkeyfile " +
                              (pki / "receiver.key").string() +
                              "\nrequire_certificate true\nuse_identity_as_username true\n"
                              "acl_file " +
                              (tmp.path / "broker" / "acl").string() + "\n";
  MosquittoBroker broker(tmp.path / "broker", options);

  const MqttOptions mr = as(pki, "mr-1", broker.port());
  const MqttSubscriber::Tls tls{mr.ca_file, mr.cert_file, mr.key_file};
  MqttSubscriber sub(broker.port(), "wandrec/#", "", false, 1, &tls);
  ASSERT_TRUE(wait_until([&] { return sub.subscribed(); }, 5s));

  // the receiver publishes a take
  fs::create_directories(tmp.path / "store" / "wand-a" / "S1");
  test::write_file(tmp.path / "store" / "wand-a" / "S1" / "take.bin", "take bytes");
  {
    TakePublisherConfig c;
    c.dir = tmp.path / "store";
    c.mqtt = as(pki, "receiver", broker.port());
    c.settle = 100ms;
    TakePublisher pub(c);
    ASSERT_TRUE(wait_until([&] { return pub.stats().takes == 1; }, 10s));
  }
  // a wand publishes its own live topic, and tries another's and the takes'
  {
    LiveOptions own{as(pki, "wand-a", broker.port()), "wandrec/live/wand-a/pose", 60, 4};
    LiveOptions other{as(pki, "wand-a", broker.port()), "wandrec/live/wand-b/pose", 60, 4};
    LivePublisher a(own), b(other);
    ASSERT_TRUE(wait_until([&] { return a.stats().connected && b.stats().connected; }, 5s));
    for (int i = 0; i < 5; ++i) {
      a.offer(LivePose{});
      b.offer(LivePose{});
      std::this_thread::sleep_for(30ms);
    }
    ASSERT_TRUE(wait_until([&] { return a.stats().sent == 5 && b.stats().sent == 5; }, 5s));
    MqttPublisher squat(as(pki, "wand-a", broker.port()));
    squat.publish_retained("wandrec/takes/wand-b/S9/take.bin", "forged");  // acked, not passed on
  }
  std::this_thread::sleep_for(500ms);
  std::map<std::string, int> topics;
  for (const auto& m : sub.messages()) ++topics[m.topic];
  EXPECT_EQ(topics["wandrec/takes/wand-a/S1/take.bin"], 1);
  EXPECT_EQ(topics["wandrec/takes/wand-a/S1"], 1);
  EXPECT_EQ(topics["wandrec/live/wand-a/pose"], 5);
  EXPECT_EQ(topics.count("wandrec/live/wand-b/pose"), 0u);
  EXPECT_EQ(topics.count("wandrec/takes/wand-b/S9/take.bin"), 0u);
  EXPECT_EQ(topics.size(), 3u);

  // no client certificate: not let in
  MqttOptions anonymous = mr;
  anonymous.cert_file.clear();
  anonymous.key_file.clear();
  anonymous.publish_timeout = 1500ms;
  MqttPublisher nobody(anonymous);
  EXPECT_THROW(nobody.publish_retained("wandrec/takes/x/S/f", "x"), MqttError);
  EXPECT_EQ(nobody.connections(), 0u);
}

}  // namespace
}  // namespace wandrec::net
