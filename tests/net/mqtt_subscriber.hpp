// SPDX-License-Identifier: MIT
#pragma once
// An MQTT subscriber for tests, on libmosquitto's own network thread: it
// connects (and reconnects after a broker restart), subscribes to `filter`
// and keeps every message that arrives, in order, with the time it arrived.
// A persistent subscriber (clean_session false, a fixed client id)
// subscribes only when the broker has no session of it, so after a restart
// it gets what was queued for it, not the retained messages again, and
// every delivery it counts is one the broker sent it once more.
#include <mosquitto.h>

#include <chrono>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace wandrec::net::test {

struct MqttMessage {
  std::string topic;
  std::string payload;
  bool retain = false;
  int qos = 0;
  std::chrono::steady_clock::time_point arrived;
};

class MqttSubscriber {
 public:
  // TLS to the broker: the CA file, and a client certificate and key.
  struct Tls {
    std::string ca, cert, key;
  };
  MqttSubscriber(std::uint16_t port, std::string filter, std::string client_id = "",
                 bool persistent = false, int qos = 1, const Tls* tls = nullptr)
      : filter_(std::move(filter)), persistent_(persistent), qos_(qos) {
    mosquitto_lib_init();
    m_ = mosquitto_new(client_id.empty() ? nullptr : client_id.c_str(), !persistent, this);
    if (!m_) throw std::runtime_error("mosquitto_new failed");
    if (tls && mosquitto_tls_set(m_, tls->ca.c_str(), nullptr, tls->cert.c_str(), tls->key.c_str(),
                                 nullptr) != MOSQ_ERR_SUCCESS) {
      mosquitto_destroy(m_);
      throw std::runtime_error("subscriber: TLS files refused");
    }
    mosquitto_connect_with_flags_callback_set(m_, &MqttSubscriber::on_connect);
    mosquitto_message_callback_set(m_, &MqttSubscriber::on_message);
    mosquitto_subscribe_callback_set(m_, &MqttSubscriber::on_subscribe);
    mosquitto_reconnect_delay_set(m_, 1, 1, false);
    if (mosquitto_connect_async(m_, "127.0.0.1", port, 30) != MOSQ_ERR_SUCCESS ||
        mosquitto_loop_start(m_) != MOSQ_ERR_SUCCESS) {
      mosquitto_destroy(m_);
      throw std::runtime_error("subscriber cannot connect to port " + std::to_string(port));
    }
  }
  ~MqttSubscriber() {
    mosquitto_disconnect(m_);
    mosquitto_loop_stop(m_, false);
    mosquitto_destroy(m_);
  }
  MqttSubscriber(const MqttSubscriber&) = delete;
  MqttSubscriber& operator=(const MqttSubscriber&) = delete;

  bool subscribed() const {
    std::lock_guard lock(mutex_);
    return subscribed_;
  }
  std::vector<MqttMessage> messages() const {
    std::lock_guard lock(mutex_);
    return messages_;
  }
  std::size_t count() const {
    std::lock_guard lock(mutex_);
    return messages_.size();
  }
  // Called on the network thread for each message, after it is kept.
  void on_each(std::function<void(const MqttMessage&)> fn) {
    std::lock_guard lock(mutex_);
    each_ = std::move(fn);
  }

 private:
  static void on_connect(mosquitto* m, void* self, int rc, int flags) {
    auto& s = *static_cast<MqttSubscriber*>(self);
    if (rc != 0) return;
    const bool session_present = (flags & 1) != 0;
    if (!s.persistent_ || !session_present) {
      mosquitto_subscribe(m, nullptr, s.filter_.c_str(), s.qos_);
    } else {
      std::lock_guard lock(s.mutex_);
      s.subscribed_ = true;
    }
  }
  static void on_subscribe(mosquitto*, void* self, int, int, const int*) {
    auto& s = *static_cast<MqttSubscriber*>(self);
    std::lock_guard lock(s.mutex_);
    s.subscribed_ = true;
  }
  static void on_message(mosquitto*, void* self, const mosquitto_message* msg) {
    auto& s = *static_cast<MqttSubscriber*>(self);
    MqttMessage m;
    m.arrived = std::chrono::steady_clock::now();
    m.topic = msg->topic;
    m.payload.assign(static_cast<const char*>(msg->payload),
                     static_cast<std::size_t>(msg->payloadlen));
    m.retain = msg->retain;
    m.qos = msg->qos;
    std::lock_guard lock(s.mutex_);
    s.messages_.push_back(m);
    if (s.each_) s.each_(s.messages_.back());
  }

  mosquitto* m_ = nullptr;
  std::string filter_;
  bool persistent_;
  int qos_;
  mutable std::mutex mutex_;
  bool subscribed_ = false;
  std::vector<MqttMessage> messages_;
  std::function<void(const MqttMessage&)> each_;
};

}  // namespace wandrec::net::test
