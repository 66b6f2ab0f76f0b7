// SPDX-License-Identifier: MIT
// MqttPublisher on libmosquitto (mosquitto.h, 2.0): its own network thread
// (mosquitto_loop_start) connects, reconnects and calls back on_connect,
// on_disconnect and on_publish, which update State under its mutex;
// publish_retained() waits on State's condition variable.
#include "daemon/net/mqtt_publisher.hpp"

#include <mosquitto.h>

#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <limits>
#include <mutex>
#include <set>
#include <vector>

namespace wandrec::net {
namespace {

// MQTT's largest payload (the remaining-length field's limit, less headers).
constexpr std::size_t kMaxPayload = 268435455 - 65536;

void init_library() {
  static const int rc = mosquitto_lib_init();  // once per process, never undone
  (void)rc;
}

bool readable(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return static_cast<bool>(in);
}

void check_topic(const std::string& topic) {
  if (mosquitto_pub_topic_check2(topic.data(), topic.size()) != MOSQ_ERR_SUCCESS ||
      mosquitto_validate_utf8(topic.data(), static_cast<int>(topic.size())) != MOSQ_ERR_SUCCESS) {
    throw MqttError("MQTT topic \"" + topic +
                    "\" cannot be published to (empty, too long, wildcards or bad UTF-8)");
  }
}

}  // namespace

std::string check_mqtt_options(const MqttOptions& o, const MqttOptionNames& n) {
  if (o.cert_file.empty() != o.key_file.empty()) {
    return o.cert_file.empty() ? n.key_file + " is given without " + n.cert_file
                               : n.cert_file + " is given without " + n.key_file;
  }
  if (!o.cert_file.empty() && o.ca_file.empty()) {
    return n.cert_file + " needs " + n.ca_file + " (a client certificate is sent over TLS only)";
  }
  const std::pair<const std::string*, const std::string*> files[] = {
      {&o.ca_file, &n.ca_file}, {&o.cert_file, &n.cert_file}, {&o.key_file, &n.key_file}};
  for (const auto& [path, name] : files) {
    if (!path->empty() && !readable(*path)) {
      return *name + " '" + *path + "' cannot be read: " + std::strerror(errno);
    }
  }
  return "";
}

std::string read_password_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw MqttError(what + " '" + path + "' cannot be read: " + std::strerror(errno));
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.empty()) throw MqttError(what + " '" + path + "': the first line is empty");
  return line;
}

struct MqttPublisher::State {
  MqttOptions options;
  std::string broker;  // "host:port", for messages
  mosquitto* client = nullptr;
  mutable std::mutex mutex;
  std::condition_variable changed;
  bool connected = false;
  std::uint64_t connections = 0;
  std::uint64_t generation = 0;  // connection losses so far
  std::uint64_t resends = 0;
  std::string refused;    // the broker's CONNACK refusal, if any
  std::set<int> pending;  // message ids a publish_retained() waits for
  std::set<int> acked;    // ... of which the broker acknowledged these
  std::set<int> unsent;   // QoS 0 message ids not yet written to the socket

  static State& of(void* self) { return *static_cast<State*>(self); }
  static void on_connect(mosquitto*, void* self, int rc) {
    State& s = of(self);
    std::lock_guard lock(s.mutex);
    if (rc == 0) {
      s.connected = true;
      ++s.connections;
      s.refused.clear();
    } else {
      s.refused = mosquitto_connack_string(rc);
    }
    s.changed.notify_all();
  }
  static void on_disconnect(mosquitto*, void* self, int) {
    State& s = of(self);
    std::lock_guard lock(s.mutex);
    if (s.connected) ++s.generation;
    s.connected = false;
    s.unsent.clear();  // libmosquitto drops queued QoS 0 messages with the connection
    s.changed.notify_all();
  }
  static void on_publish(mosquitto*, void* self, int mid) {
    State& s = of(self);
    std::lock_guard lock(s.mutex);
    if (s.pending.count(mid)) s.acked.insert(mid);
    s.unsent.erase(mid);
    s.changed.notify_all();
  }
};

MqttPublisher::MqttPublisher(MqttOptions options) : state_(std::make_unique<State>()) {
  State& s = *state_;
  s.options = std::move(options);
  s.broker = s.options.host + ":" + std::to_string(s.options.port);
  init_library();
  s.client =
      mosquitto_new(s.options.client_id.empty() ? nullptr : s.options.client_id.c_str(), true, &s);
  if (!s.client) {
    throw MqttError("cannot create an MQTT client for " + s.broker + ": " + std::strerror(errno));
  }
  mosquitto_int_option(s.client, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V311);
  mosquitto_connect_callback_set(s.client, &State::on_connect);
  mosquitto_disconnect_callback_set(s.client, &State::on_disconnect);
  mosquitto_publish_callback_set(s.client, &State::on_publish);
  const std::string bad = check_mqtt_options(s.options);
  if (!bad.empty()) {
    mosquitto_destroy(s.client);
    throw MqttError("MQTT broker " + s.broker + ": " + bad);
  }
  if (!s.options.ca_file.empty()) {
    const int rc = mosquitto_tls_set(
        s.client, s.options.ca_file.c_str(), nullptr,
        s.options.cert_file.empty() ? nullptr : s.options.cert_file.c_str(),
        s.options.key_file.empty() ? nullptr : s.options.key_file.c_str(), nullptr);
    if (rc != MOSQ_ERR_SUCCESS) {
      mosquitto_destroy(s.client);
      throw MqttError("MQTT broker " + s.broker + ": TLS files refused: " + mosquitto_strerror(rc));
    }
  }
  if (!s.options.username.empty()) {
    mosquitto_username_pw_set(s.client, s.options.username.c_str(),
                              s.options.password.empty() ? nullptr : s.options.password.c_str());
  }
  mosquitto_reconnect_delay_set(s.client, static_cast<unsigned>(s.options.reconnect_min.count()),
                                static_cast<unsigned>(s.options.reconnect_max.count()), true);
  // A broker that is not up yet is no error: the network thread retries.
  const int rc = mosquitto_connect_async(s.client, s.options.host.c_str(), s.options.port,
                                         static_cast<int>(s.options.keepalive.count()));
  if (rc == MOSQ_ERR_INVAL) {
    mosquitto_destroy(s.client);
    throw MqttError("bad MQTT broker address " + s.broker);
  }
  if (mosquitto_loop_start(s.client) != MOSQ_ERR_SUCCESS) {
    mosquitto_destroy(s.client);
    throw MqttError("cannot start the MQTT client thread for " + s.broker);
  }
}

MqttPublisher::~MqttPublisher() {
  mosquitto_disconnect(state_->client);
  mosquitto_loop_stop(state_->client, false);
  mosquitto_destroy(state_->client);
}

void MqttPublisher::publish_retained(const std::string& topic, std::string_view payload) {
  State& s = *state_;
  check_topic(topic);
  if (payload.empty()) {
    // an empty retained message is MQTT's way to delete the topic's message
    throw MqttError("MQTT message for \"" + topic +
                    "\" is empty (it would clear the retained message)");
  }
  if (payload.size() > kMaxPayload) {
    throw MqttError("MQTT message for \"" + topic + "\" is " + std::to_string(payload.size()) +
                    " bytes, over MQTT's limit of " + std::to_string(kMaxPayload));
  }
  const auto deadline = std::chrono::steady_clock::now() + s.options.publish_timeout;
  constexpr auto kNotSent = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t sent_in = kNotSent;  // the connection generation it was last sent in
  std::vector<int> mids;
  std::unique_lock lock(s.mutex);
  auto forget = [&] {
    for (int mid : mids) {
      s.pending.erase(mid);
      s.acked.erase(mid);
    }
  };
  for (;;) {
    for (int mid : mids) {
      if (s.acked.count(mid)) {
        forget();
        return;
      }
    }
    if (s.connected && sent_in != s.generation) {
      // Sent with the lock held, so on_publish cannot see the id before it
      // is pending (libmosquitto's thread calls back without its own locks
      // that mosquitto_publish takes).
      int mid = 0;
      const int rc = mosquitto_publish(s.client, &mid, topic.c_str(),
                                       static_cast<int>(payload.size()), payload.data(), 1, true);
      if (rc == MOSQ_ERR_SUCCESS) {
        if (sent_in != kNotSent) ++s.resends;
        sent_in = s.generation;
        mids.push_back(mid);
        s.pending.insert(mid);
      } else if (rc != MOSQ_ERR_NO_CONN && rc != MOSQ_ERR_CONN_LOST) {
        forget();
        throw MqttError("MQTT publish of \"" + topic + "\" to " + s.broker + ": " +
                        mosquitto_strerror(rc));
      }
    }
    if (s.changed.wait_until(lock, deadline) == std::cv_status::timeout) {
      bool acked = false;
      for (int mid : mids) acked = acked || s.acked.count(mid) > 0;
      forget();
      if (acked) return;
      throw MqttError("MQTT broker " + s.broker + " did not acknowledge \"" + topic + "\" within " +
                      std::to_string(s.options.publish_timeout.count()) + " ms (" +
                      (s.connected         ? "connected"
                       : s.refused.empty() ? "not connected"
                                           : "connection refused: " + s.refused) +
                      ")");
    }
  }
}

bool MqttPublisher::try_publish(const std::string& topic, std::string_view payload,
                                std::size_t max_unsent) {
  State& s = *state_;
  check_topic(topic);
  if (payload.size() > kMaxPayload) return false;
  std::lock_guard lock(s.mutex);
  if (!s.connected || s.unsent.size() >= max_unsent) return false;
  int mid = 0;
  const int rc = mosquitto_publish(s.client, &mid, topic.c_str(), static_cast<int>(payload.size()),
                                   payload.data(), 0, false);
  if (rc != MOSQ_ERR_SUCCESS) return false;
  s.unsent.insert(mid);
  return true;
}

bool MqttPublisher::connected() const {
  std::lock_guard lock(state_->mutex);
  return state_->connected;
}

std::uint64_t MqttPublisher::connections() const {
  std::lock_guard lock(state_->mutex);
  return state_->connections;
}

std::uint64_t MqttPublisher::resends() const {
  std::lock_guard lock(state_->mutex);
  return state_->resends;
}

}  // namespace wandrec::net
