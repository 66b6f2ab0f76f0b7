// SPDX-License-Identifier: MIT
#include "daemon/net/live_publisher.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

namespace wandrec::net {

using Clock = std::chrono::steady_clock;

std::string live_json(const LivePose& p, std::uint64_t seq) {
  char buf[512];
  const auto& x = p.position_mm;
  const auto& q = p.quaternion;
  const int n =
      std::snprintf(buf, sizeof buf,
                    "{\"t\":%.6f,\"seq\":%llu,\"position_mm\":[%.3f,%.3f,%.3f],"
                    "\"quaternion\":[%.6f,%.6f,%.6f,%.6f],\"state\":\"%s\",\"session\":\"",
                    static_cast<double>(p.t_ns) * 1e-9, static_cast<unsigned long long>(seq), x[0],
                    x[1], x[2], q[0], q[1], q[2], q[3], p.recording ? "recording" : "idle");
  std::string out(buf, n > 0 ? static_cast<std::size_t>(n) : 0);
  out += p.session;  // a session id: [A-Za-z0-9._-] only, nothing to escape
  out += "\"}";
  return out;
}

LivePublisher::LivePublisher(LiveOptions options) : options_(std::move(options)) {
  if (!(options_.max_rate_hz > 0) || !std::isfinite(options_.max_rate_hz))
    throw MqttError("live pose rate must be above 0 Hz");
  pub_ = std::make_unique<MqttPublisher>(options_.mqtt);
  // a topic MQTT refuses fails here, not later on the thread
  (void)pub_->try_publish(options_.topic, "", 0);
  thread_ = std::thread([this] { run(); });
}

LivePublisher::~LivePublisher() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  pub_.reset();
}

void LivePublisher::offer(const LivePose& pose) {
  {
    std::lock_guard lock(mutex_);
    latest_ = pose;
    fresh_ = true;
    ++stats_.offered;
  }
  wake_.notify_one();
}

LivePublisher::Stats LivePublisher::stats() const {
  std::lock_guard lock(mutex_);
  Stats s = stats_;
  s.connected = pub_ && pub_->connected();
  return s;
}

void LivePublisher::run() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / options_.max_rate_hz));
  Clock::time_point slot{};  // earliest time of the next message
  std::uint64_t seq = 0;
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || fresh_; });
    if (stop_) return;
    if (Clock::now() < slot) {
      // rate limit: the newest pose at the slot's start is the one sent
      wake_.wait_until(lock, slot, [&] { return stop_; });
      if (stop_) return;
    }
    const LivePose pose = latest_;
    fresh_ = false;
    lock.unlock();
    const auto now = Clock::now();
    // keep to the slot grid while keeping up, so the rate stays at the limit
    slot = now < slot + period ? slot + period : now + period;
    const bool sent =
        pub_->try_publish(options_.topic, live_json(pose, ++seq), options_.max_unsent);
    lock.lock();
    ++(sent ? stats_.sent : stats_.dropped);
  }
}

}  // namespace wandrec::net
