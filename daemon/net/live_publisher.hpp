// SPDX-License-Identifier: MIT
#pragma once
// LivePublisher: the daemon's live pose stream to an MQTT broker, for MR
// clients that show the wand while it records. Each message goes QoS 0, not
// retained, on one topic (wandrec/live/<client>/pose), at most one per
// 1/max_rate_hz slot (the newest pose offered wins; older ones in between
// are superseded, not sent), as one line of JSON:
//
//   {"t": 1234.567890, "seq": 42, "position_mm": [x, y, z],
//    "quaternion": [w, x, y, z], "state": "recording", "session": "<id>"}
//
// `t` is the pose's capture time in seconds of the daemon's CLOCK_MONOTONIC
// (compare differences; on the same machine, with the subscriber's own
// CLOCK_MONOTONIC); `state` is "recording" with the session id while a
// take is open, else "idle" with session "".
//
// offer() never waits for the network: it stores the pose and wakes the
// publisher's own thread. A broker that is down, or too slow to take the
// messages (more than `max_unsent` not yet written to its socket), makes
// that thread drop the message, counted in stats().dropped.
#include <array>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "daemon/net/mqtt_publisher.hpp"

namespace wandrec::net {

struct LivePose {
  std::int64_t t_ns = 0;  // capture time, CLOCK_MONOTONIC
  std::array<double, 3> position_mm{};
  std::array<double, 4> quaternion{1, 0, 0, 0};  // w x y z
  bool recording = false;
  std::string session;
};

struct LiveOptions {
  MqttOptions mqtt;
  std::string topic = "wandrec/live/wand/pose";
  double max_rate_hz = 60;
  std::size_t max_unsent = 4;
};

// The JSON line of one pose (see above).
std::string live_json(const LivePose& pose, std::uint64_t seq);

class LivePublisher {
 public:
  // Throws MqttError for a topic MQTT refuses or a client that cannot be
  // made; a broker that is not up is retried in the background.
  explicit LivePublisher(LiveOptions options);
  ~LivePublisher();
  LivePublisher(const LivePublisher&) = delete;
  LivePublisher& operator=(const LivePublisher&) = delete;

  // Any thread; returns at once.
  void offer(const LivePose& pose);

  struct Stats {
    std::uint64_t offered = 0;  // poses given to offer()
    std::uint64_t sent = 0;     // messages handed to the broker connection
    std::uint64_t dropped = 0;  // due to be sent, but the broker was down or behind
    bool connected = false;
  };
  Stats stats() const;

 private:
  void run();

  LiveOptions options_;
  std::unique_ptr<MqttPublisher> pub_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  LivePose latest_;
  bool fresh_ = false;
  bool stop_ = false;
  Stats stats_;
  std::thread thread_;
};

}  // namespace wandrec::net
