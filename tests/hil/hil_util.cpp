// SPDX-License-Identifier: MIT
#include "tests/hil/hil_util.hpp"

#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace wandrec::hil {

std::optional<std::string> env(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return std::nullopt;
  return std::string(v);
}

std::int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::string results_dir() {
  return env("WANDREC_HIL_RESULTS").value_or("");
}

void touch_result(const std::string& name) {
  std::ofstream f(results_dir() + "/" + name, std::ios::trunc);
  if (!f) throw std::runtime_error("cannot create " + results_dir() + "/" + name);
}

bool result_exists(const std::string& name) {
  return std::ifstream(results_dir() + "/" + name).good();
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void write_sysfs(const std::string& path, const std::string& value) {
  std::ofstream f(path);
  f << value;
  f.flush();
  if (!f) throw std::runtime_error("cannot write '" + value + "' to " + path);
}

bool wait_until(const std::function<bool()>& ready, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!ready()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

void EventCollector::push_event(const drivers::ButtonEvent& event) {
  {
    std::lock_guard lock(mutex_);
    events_.push_back(event);
  }
  cv_.notify_all();
}

void EventCollector::end_of_stream(const std::string& reason) {
  {
    std::lock_guard lock(mutex_);
    end_reason_ = reason;
  }
  cv_.notify_all();
}

std::vector<drivers::ButtonEvent> EventCollector::events() const {
  std::lock_guard lock(mutex_);
  return events_;
}

bool EventCollector::wait_for(std::size_t n, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return events_.size() >= n; });
}

bool EventCollector::wait_for(const std::string& button, drivers::ButtonAction action,
                              std::chrono::milliseconds timeout) const {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] {
    for (const auto& e : events_)
      if (e.button == button && e.action == action) return true;
    return false;
  });
}

void FrameCollector::push_frame(const drivers::Frame& f) {
  CapturedFrame c{f.width, f.height, f.stride, f.format, f.timestamp_ns, f.sequence, {}, false};
  c.size_ok = f.width > 0 && f.height > 0 && f.stride >= f.width &&
              f.data.size() >= static_cast<std::size_t>(f.stride) * (f.height - 1) + f.width;
  if (c.size_ok) {
    c.luma.resize(static_cast<std::size_t>(f.width) * f.height);
    for (int y = 0; y < f.height; ++y)
      std::memcpy(c.luma.data() + static_cast<std::size_t>(y) * f.width,
                  f.data.data() + static_cast<std::size_t>(y) * f.stride, f.width);
  }
  std::size_t n;
  {
    std::lock_guard lock(mutex_);
    frames_.push_back(std::move(c));
    n = frames_.size();
  }
  cv_.notify_all();
  if (slow_every_ > 0 && n % static_cast<std::size_t>(slow_every_) == 0)
    std::this_thread::sleep_for(slow_);
}

bool FrameCollector::wait_for(std::size_t n, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return cv_.wait_for(lock, timeout, [&] { return frames_.size() >= n; });
}

std::vector<CapturedFrame> FrameCollector::take() {
  std::lock_guard lock(mutex_);
  return std::move(frames_);
}

}  // namespace wandrec::hil
