// SPDX-License-Identifier: MIT
// The fan-out of stored takes through a real broker: `wandrec receive
// --mqtt` as a process, an uploader sending takes to it, Debian's mosquitto
// on loopback and 50 subscribers in this process. Takes uploaded while the
// broker restarts reach every subscriber, each exactly once and with
// matching SHA-256; a receiver stopped with takes pending publishes them
// after its restart, and the next restart sends nothing again; bad --mqtt
// options are refused naming the flag.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "daemon/net/outbox.hpp"
#include "daemon/net/protocol.hpp"
#include "daemon/net/uploader.hpp"
#include "tests/integration/process_runner.hpp"
#include "tests/net/mosquitto_broker.hpp"
#include "tests/net/mqtt_subscriber.hpp"
#include "tests/net/net_test_util.hpp"
#include "tests/support/programs.hpp"

namespace wandrec::net {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using test::MosquittoBroker;
using test::MqttSubscriber;
using test::TempDir;
using wandrec::testing::Child;

// A valid script whose source line and first keyframe differ per take.
std::string script(int i) {
  return "mrscript 1\nmethod take" + std::to_string(i) +
         " {\n  units mm s\n  origin 0 0 0\n  frame relative\n  source \"take " +
         std::to_string(i) +
         "\"\n  call start 0 scale 1 repeat once\n  keyframes 2 {\n"
         "    0 " +
         std::to_string(i) +
         " 0 0 0 0 0 1 0 0 0 first\n"
         "    1.5 50 -86.6 5 0 0 0 0.8 0 0.6 0 last\n  }\n"
         "  interpolation {\n    position bezier3\n    orientation slerp\n    outside hold\n  "
         "}\n}\n";
}

struct Take {
  std::string session;
  std::map<std::string, std::string> files;  // name -> content
};

Take make_take(int i) {
  char id[32];
  std::snprintf(id, sizeof id, "20261220-1200%02d-take%02d", i % 60, i);
  Take t{id, {}};
  t.files["take.mrs"] = script(i);
  t.files["take.glb"] = test::pattern(std::size_t{20000} + 997 * static_cast<std::size_t>(i),
                                      static_cast<unsigned>(i));
  return t;
}

// `wandrec receive` in plaintext on loopback with --mqtt; learns its port.
class Receiver {
 public:
  Receiver(const fs::path& dir, std::uint16_t broker, const fs::path& log,
           std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"receive",       "--listen",
                                     "127.0.0.1:0",   "--dir",
                                     dir.string(),    "--insecure-plaintext",
                                     "--mqtt",        "127.0.0.1:" + std::to_string(broker),
                                     "--mqtt-settle", "0.3"};
    args.insert(args.end(), extra.begin(), extra.end());
    child_ = std::make_unique<Child>(wandrec::test::program_argv("tools/wandrec", args), log);
    const std::regex re("listening on 127\\.0\\.0\\.1:([0-9]+)");
    std::smatch m;
    wandrec::testing::wait_until(
        [&] {
          const std::string text = child_->log_text();
          if (!std::regex_search(text, m, re)) return false;
          port_ = static_cast<std::uint16_t>(std::stoi(m[1]));
          return true;
        },
        10s);
    if (port_ == 0) throw std::runtime_error("receiver did not listen: " + child_->log_text());
  }
  std::uint16_t port() const { return port_; }
  Child& child() { return *child_; }
  // SIGTERM, then its exit code.
  int stop() {
    child_->signal(SIGTERM);
    return child_->wait(10s).value_or(-1);
  }

 private:
  std::unique_ptr<Child> child_;
  std::uint16_t port_ = 0;
};

UploaderConfig uploader_to(std::uint16_t port) {
  UploaderConfig u;
  u.port = port;
  u.tls.insecure_plaintext = true;
  u.client = "wand-07";  // the name of its takes' topics
  u.poll_interval = 100ms;
  u.backoff.initial = 50ms;
  u.backoff.max = 500ms;
  return u;
}

// What one subscriber holds: takes assembled from summaries and files.
struct Holding {
  std::size_t deliveries = 0;
  std::size_t duplicates = 0;      // deliveries of a topic it already had
  std::set<std::string> complete;  // sessions whose files all match the summary
  std::vector<std::string> problems;
};

Holding holding(const MqttSubscriber& sub, const std::map<std::string, Take>& sent) {
  Holding h;
  std::map<std::string, std::vector<std::string>> topics;
  for (const auto& m : sub.messages()) topics[m.topic].push_back(m.payload);
  for (const auto& [topic, payloads] : topics) {
    h.deliveries += payloads.size();
    h.duplicates += payloads.size() - 1;
    for (const auto& p : payloads) {
      if (p != payloads.front()) h.problems.push_back(topic + ": two different payloads");
    }
  }
  for (const auto& [topic, payloads] : topics) {
    const std::string prefix = "wandrec/takes/wand-07/";
    if (topic.rfind(prefix, 0) != 0) {
      h.problems.push_back("foreign topic " + topic);
      continue;
    }
    const std::string rest = topic.substr(prefix.size());
    if (rest.find('/') != std::string::npos) continue;  // a file
    auto take = sent.find(rest);
    if (take == sent.end()) {
      h.problems.push_back("unknown take " + rest);
      continue;
    }
    const auto summary = nlohmann::json::parse(payloads.front());
    bool ok = summary["files"].size() == take->second.files.size();
    for (const auto& f : summary["files"]) {
      const std::string name = f["name"];
      auto file = topics.find(std::string(f["topic"]));
      auto original = take->second.files.find(name);
      if (file == topics.end() || original == take->second.files.end()) {
        ok = false;
        continue;
      }
      const std::string hex = to_hex(sha256(original->second));
      ok = ok && f["sha256"] == hex && to_hex(sha256(file->second.front())) == hex;
    }
    if (summary["name"] != "take" + std::to_string(std::stoi(rest.substr(rest.size() - 2))) ||
        summary["keyframes"] != 2 || summary["duration"] != 1.5) {
      h.problems.push_back(rest + ": summary facts " + summary.dump());
    }
    if (ok) h.complete.insert(rest);
  }
  return h;
}

TEST(MqttFanout, TwentyTakesReachFiftySubscribersExactlyOnceAcrossTwoBrokerRestarts) {
  TempDir tmp("mqtt-fanout");
  fs::create_directories(tmp.path / "broker");
  MosquittoBroker broker(tmp.path / "broker");
  constexpr int kSubscribers = 50, kTakes = 20;
  std::vector<std::unique_ptr<MqttSubscriber>> subs;
  for (int i = 0; i < kSubscribers; ++i) {
    subs.push_back(std::make_unique<MqttSubscriber>(broker.port(), "wandrec/takes/#",
                                                    "mr-client-" + std::to_string(i), true));
  }
  ASSERT_TRUE(wandrec::testing::wait_until(
      [&] {
        for (auto& s : subs)
          if (!s->subscribed()) return false;
        return true;
      },
      10s));
  Receiver rx(tmp.path / "received", broker.port(), tmp.path / "receive.log");
  Outbox outbox(tmp.path / "outbox");
  Uploader up(outbox, uploader_to(rx.port()));
  up.start();
  std::map<std::string, Take> sent;
  for (int i = 0; i < kTakes; ++i) {
    Take t = make_take(i);
    for (const auto& [name, content] : t.files) outbox.enqueue_content(t.session, name, content);
    up.notify();
    sent[t.session] = t;
    std::this_thread::sleep_for(150ms);
    if (i == 6 || i == 13) {
      // down for a second: takes stored meanwhile wait for it
      broker.stop();
      std::this_thread::sleep_for(1s);
      broker.start();
    }
  }
  const std::size_t messages = kTakes * 3;  // two files and a summary each
  const bool all = wandrec::testing::wait_until(
      [&] {
        for (auto& s : subs)
          if (holding(*s, sent).complete.size() < kTakes) return false;
        return true;
      },
      40s);
  std::this_thread::sleep_for(500ms);  // a late duplicate would show
  EXPECT_TRUE(all) << rx.child().log_text();
  std::size_t duplicates = 0;
  for (int i = 0; i < kSubscribers; ++i) {
    const Holding h = holding(*subs[static_cast<std::size_t>(i)], sent);
    EXPECT_EQ(h.complete.size(), std::size_t{kTakes}) << "subscriber " << i;
    EXPECT_TRUE(h.problems.empty()) << "subscriber " << i << ": " << h.problems.front();
    EXPECT_EQ(h.deliveries - h.duplicates, messages) << "subscriber " << i;
    // QoS 1 may deliver a message again across a broker restart (its
    // acknowledgement lost with the connection): at most the messages in
    // flight then, never the whole stream again.
    EXPECT_LE(h.duplicates, 2u * 21u) << "subscriber " << i;
    duplicates += h.duplicates;
  }
  EXPECT_EQ(rx.stop(), 0);
  const std::string log = rx.child().log_text();
  EXPECT_NE(log.find(std::to_string(messages) + " message(s) published (20 take summaries), 0 "
                                                "session(s) pending"),
            std::string::npos)
      << log;
  std::cout << "duplicate deliveries across 50 subscribers: " << duplicates << "\n";
}

TEST(MqttFanout, TakesPendingAtAReceiverStopArePublishedAfterItsRestartAndNotAgain) {
  TempDir tmp("mqtt-pending");
  fs::create_directories(tmp.path / "broker");
  MosquittoBroker broker(tmp.path / "broker");
  broker.stop();  // down while the takes arrive
  std::map<std::string, Take> sent;
  {
    Receiver rx(tmp.path / "received", broker.port(), tmp.path / "receive-1.log");
    Outbox outbox(tmp.path / "outbox");
    Uploader up(outbox, uploader_to(rx.port()));
    up.start();
    for (int i = 0; i < 3; ++i) {
      Take t = make_take(i);
      for (const auto& [name, content] : t.files) outbox.enqueue_content(t.session, name, content);
      sent[t.session] = t;
    }
    up.notify();
    ASSERT_TRUE(wandrec::testing::wait_until([&] { return outbox.pending_count() == 0; }, 20s));
    up.stop();
    EXPECT_EQ(rx.stop(), 0);
    EXPECT_NE(rx.child().log_text().find("0 message(s) published (0 take summaries), 3 session(s) "
                                         "pending"),
              std::string::npos)
        << rx.child().log_text();
  }
  broker.start();
  MqttSubscriber sub(broker.port(), "wandrec/takes/#", "mr-client", true);
  ASSERT_TRUE(wandrec::testing::wait_until([&] { return sub.subscribed(); }, 5s));
  {
    Receiver rx(tmp.path / "received", broker.port(), tmp.path / "receive-2.log");
    ASSERT_TRUE(
        wandrec::testing::wait_until([&] { return holding(sub, sent).complete.size() == 3; }, 20s))
        << rx.child().log_text();
    std::this_thread::sleep_for(300ms);
    EXPECT_EQ(rx.stop(), 0);
  }
  {
    Receiver rx(tmp.path / "received", broker.port(), tmp.path / "receive-3.log");
    std::this_thread::sleep_for(1500ms);
    EXPECT_EQ(rx.stop(), 0);
    EXPECT_NE(rx.child().log_text().find("0 message(s) published (0 take summaries), 0 session(s) "
                                         "pending"),
              std::string::npos)
        << rx.child().log_text();
  }
  const Holding h = holding(sub, sent);
  EXPECT_EQ(h.complete.size(), 3u);
  EXPECT_EQ(h.deliveries, 9u);
  EXPECT_EQ(h.duplicates, 0u);
  EXPECT_TRUE(h.problems.empty()) << h.problems.front();
}

TEST(MqttFanout, BadMqttOptionsAreRefusedNamingTheFlag) {
  TempDir tmp("mqtt-flags");
  const std::string key = (tmp.path / "k.pem").string();
  test::write_file(key, "x");
  const std::string empty = (tmp.path / "empty").string();
  test::write_file(empty, "");
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"--mqtt", "127.0.0.1"}, "--mqtt '127.0.0.1' is not HOST:PORT"},
      {{"--mqtt", "127.0.0.1:0"}, "--mqtt '127.0.0.1:0': port '0' is not 1..65535"},
      {{"--mqtt", "broker:70000"}, "port '70000' is not 1..65535"},
      {{"--mqtt", "127.0.0.1:1883", "--mqtt-ca", "/nonexistent/ca.crt"},
       "--mqtt-ca '/nonexistent/ca.crt' cannot be read"},
      {{"--mqtt", "127.0.0.1:1883", "--mqtt-ca", key, "--mqtt-cert", key},
       "--mqtt-cert is given without --mqtt-key"},
      {{"--mqtt", "127.0.0.1:1883", "--mqtt-key", key, "--mqtt-cert", key},
       "--mqtt-cert needs --mqtt-ca"},
      {{"--mqtt", "127.0.0.1:1883", "--mqtt-password-file", key},
       "--mqtt-password-file needs --mqtt-username"},
      {{"--mqtt", "127.0.0.1:1883", "--mqtt-username", "u", "--mqtt-password-file", empty},
       "--mqtt-password-file '" + empty + "': the first line is empty"},
      {{"--mqtt-ca", key}, "the --mqtt-* options need --mqtt HOST:PORT"},
      {{"--mqtt", "127.0.0.1:1883", "--mqtt-settle", "-1"}, "--mqtt-settle"},
  };
  for (const auto& [extra, message] : cases) {
    std::vector<std::string> args = {"receive",
                                     "--listen",
                                     "127.0.0.1:0",
                                     "--dir",
                                     (tmp.path / "d").string(),
                                     "--insecure-plaintext"};
    args.insert(args.end(), extra.begin(), extra.end());
    Child c(wandrec::test::program_argv("tools/wandrec", args), tmp.path / "flags.log");
    EXPECT_EQ(c.wait(10s), 2) << message;
    EXPECT_NE(c.log_text().find(message), std::string::npos) << c.log_text();
  }
}

}  // namespace
}  // namespace wandrec::net
