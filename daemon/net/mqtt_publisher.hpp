// SPDX-License-Identifier: MIT
#pragma once
// MqttPublisher: publishes messages to an MQTT broker (Debian's mosquitto or
// any MQTT 3.1.1 broker) through libmosquitto, retained at QoS 1, and
// returns only once the broker has acknowledged each one (PUBACK). The
// connection is kept open and re-established after a loss with an
// exponential delay; a publish whose acknowledgement did not arrive before
// the connection dropped is sent again once it is back, so delivery is at
// least once (a retained message sent twice replaces itself).
//
// try_publish() is the other kind: QoS 0, not retained, never waiting. It
// hands the message to libmosquitto only while connected and while fewer
// than a given number of earlier QoS 0 messages still wait to be written to
// the socket (a slow broker), else it drops the message and says so.
//
// TLS (a CA file, and a client certificate and key if the broker asks for
// them) and a username/password are passed to libmosquitto as given;
// check_mqtt_options() finds unreadable files before a connection is tried.
//
// Threading: libmosquitto's network thread runs between construction and
// destruction; publish_retained() and try_publish() may be called from any
// thread; publish_retained() blocks the caller only. The destructor
// disconnects and joins that thread.
#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

namespace wandrec::net {

struct MqttOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = 1883;
  // Empty: the library makes a unique id (the session is clean either way).
  std::string client_id;
  std::chrono::seconds keepalive{30};
  // Delay before a reconnect attempt: from `reconnect_min`, growing
  // (libmosquitto's exponential backoff) up to `reconnect_max` while attempts fail.
  std::chrono::seconds reconnect_min{1};
  std::chrono::seconds reconnect_max{30};
  // Longest wait of one publish_retained() for the broker's acknowledgement,
  // reconnects included.
  std::chrono::milliseconds publish_timeout{10000};
  // TLS to the broker when ca_file is set (server certificate checked
  // against it, host name included); cert_file + key_file: a client
  // certificate, for brokers with require_certificate.
  std::string ca_file;
  std::string cert_file;
  std::string key_file;
  // Username and password (MQTT CONNECT); empty username: none sent.
  std::string username;
  std::string password;
};

// A readable-file and pairing check of the TLS options (cert without key,
// key without CA, an unreadable file): the problem, naming the field as
// `names` calls it (e.g. {"--mqtt-ca", "--mqtt-cert", "--mqtt-key"}), or
// "" when fine.
struct MqttOptionNames {
  std::string ca_file = "ca_file";
  std::string cert_file = "cert_file";
  std::string key_file = "key_file";
};
std::string check_mqtt_options(const MqttOptions& options, const MqttOptionNames& names = {});

// The first line of a password file, without its line end; throws
// MqttError naming `what` and the path when it cannot be read or is empty.
std::string read_password_file(const std::string& path, const std::string& what);

// A message the broker did not acknowledge in time, a topic MQTT refuses,
// or a client libmosquitto could not create. The text names the broker and
// the topic.
class MqttError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class MqttPublisher {
 public:
  // Starts connecting (in the background: a broker that is not up yet is
  // retried); throws MqttError if the client cannot be created.
  explicit MqttPublisher(MqttOptions options);
  ~MqttPublisher();
  MqttPublisher(const MqttPublisher&) = delete;
  MqttPublisher& operator=(const MqttPublisher&) = delete;

  // Publishes `payload` (any bytes) on `topic`, retained, QoS 1, and waits
  // for the broker's PUBACK. Throws MqttError for a topic with wildcards or
  // bad UTF-8, an empty payload (MQTT would delete the retained message), a
  // payload over MQTT's 256 MB, or no acknowledgement within
  // options.publish_timeout.
  void publish_retained(const std::string& topic, std::string_view payload);

  // QoS 0, not retained, never blocking: true when handed to libmosquitto;
  // false (dropped) when not connected, or when `max_unsent` earlier QoS 0
  // messages have not been written to the socket yet. Topics as for
  // publish_retained (MqttError).
  bool try_publish(const std::string& topic, std::string_view payload, std::size_t max_unsent);

  bool connected() const;
  // Connections established so far (the first one counts; each reconnect adds one).
  std::uint64_t connections() const;
  // Messages sent again after a connection loss.
  std::uint64_t resends() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace wandrec::net
