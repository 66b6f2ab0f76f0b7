// SPDX-License-Identifier: MIT
#include "drivers/serial/wand_link_source.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "drivers/clock.hpp"

namespace wandrec::drivers {

void SerialOptions::validate() const {
  if (port.empty()) throw std::invalid_argument("serial.port: must not be empty");
  if (baud <= 0) throw std::invalid_argument("serial.baud: must be > 0");
  if (silence_ms < 10) throw std::invalid_argument("serial.silence_ms: must be >= 10");
  if (reopen_min_ms < 1) throw std::invalid_argument("serial.reopen_min_ms: must be >= 1");
  if (reopen_max_ms < reopen_min_ms) {
    throw std::invalid_argument("serial.reopen_max_ms: must be >= reopen_min_ms");
  }
}

WandLinkEventSource::WandLinkEventSource(std::unique_ptr<LinkPort> port, SerialOptions options)
    : port_(std::move(port)), options_(std::move(options)) {
  options_.validate();
}

WandLinkEventSource::~WandLinkEventSource() {
  stop();
  port_->close();
}

std::string WandLinkEventSource::describe() const {
  return "wand link on " + port_->describe() + " (" + std::to_string(options_.baud) + " baud)";
}

WandLinkStats WandLinkEventSource::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void WandLinkEventSource::start(EventSink& sink) {
  if (thread_.joinable()) throw std::logic_error("WandLinkEventSource: already started");
  sink_ = &sink;
  thread_ = std::thread([this] { run(); });
}

void WandLinkEventSource::stop() {
  if (!thread_.joinable()) return;
  stop_.request();
  thread_.join();
  stop_.reset();
  sink_ = nullptr;
}

void WandLinkEventSource::set_error(std::string message) {
  std::lock_guard lock(mutex_);
  stats_.last_error = std::move(message);
}

void WandLinkEventSource::run() {
  int backoff = options_.reopen_min_ms;
  std::string last_open_error;
  while (!stop_.requested()) {
    int fd = -1;
    try {
      fd = port_->open();
    } catch (const std::exception& e) {
      {
        std::lock_guard lock(mutex_);
        ++stats_.open_failures;
        stats_.last_error = e.what();
      }
      if (e.what() != last_open_error) {  // log each new cause once, not every retry
        spdlog::warn("wand link: {} (retrying every <= {} ms)", e.what(), options_.reopen_max_ms);
        last_open_error = e.what();
      }
      if (!stop_.sleep(backoff)) break;
      backoff = std::min(backoff * 2, options_.reopen_max_ms);
      continue;
    }
    spdlog::info("wand link: opened {}", describe());
    last_open_error.clear();
    backoff = options_.reopen_min_ms;
    {
      std::lock_guard lock(mutex_);
      stats_.connected = true;
      stats_.silent = false;
    }
    pump(fd);
    port_->close();
    parser_.reset();
    if (!stop_.requested()) release_held(monotonic_ns());
    {
      std::lock_guard lock(mutex_);
      stats_.connected = false;
      stats_.parser = parser_.counters();
    }
    if (stop_.requested()) break;
    if (!stop_.sleep(backoff)) break;
  }
}

void WandLinkEventSource::pump(int fd) {
  std::array<std::uint8_t, 512> buf{};
  std::vector<WandLinkMessage> msgs;
  std::int64_t last_valid = monotonic_ns();
  bool silent = false;
  const std::int64_t silence_ns = static_cast<std::int64_t>(options_.silence_ms) * 1'000'000;
  while (!stop_.requested()) {
    const std::int64_t now = monotonic_ns();
    const std::int64_t left = silent ? 1'000'000'000 : last_valid + silence_ns - now;
    std::array<pollfd, 2> p{{{fd, POLLIN, 0}, {stop_.fd(), POLLIN, 0}}};
    const int timeout_ms =
        static_cast<int>(std::clamp<std::int64_t>(left / 1'000'000 + 1, 1, 1000));
    const int r = ::poll(p.data(), p.size(), timeout_ms);
    if (r < 0 && errno != EINTR) {
      set_error(std::string("poll: ") + std::strerror(errno));
      return;
    }
    if (stop_.requested() || (p[1].revents & POLLIN)) return;
    bool vanished = false;
    std::string why;
    if (p[0].revents & (POLLIN | POLLHUP | POLLERR)) {
      const ssize_t n = ::read(fd, buf.data(), buf.size());
      const std::int64_t t = monotonic_ns();
      if (n > 0) {
        const std::uint64_t ok_before = parser_.counters().lines_ok;
        msgs.clear();
        parser_.feed(std::span(buf.data(), static_cast<std::size_t>(n)), t, msgs);
        dispatch(msgs);
        if (parser_.counters().lines_ok != ok_before) {
          last_valid = t;
          if (silent) {
            spdlog::info("wand link: {} talking again", port_->describe());
            silent = false;
            std::lock_guard lock(mutex_);
            stats_.silent = false;
          }
        }
      } else if (n == 0) {
        vanished = true;
        why = "end of file (peer closed)";
      } else if (errno != EAGAIN && errno != EINTR) {
        vanished = true;
        why = std::strerror(errno);
      }
    } else if (p[0].revents & POLLNVAL) {
      vanished = true;
      why = "fd no longer valid";
    }
    if (vanished) {
      spdlog::warn("wand link: {} vanished: {}; reopening", port_->describe(), why);
      std::lock_guard lock(mutex_);
      ++stats_.disconnects;
      stats_.last_error = port_->describe() + " vanished: " + why;
      return;
    }
    if (!silent && monotonic_ns() - last_valid >= silence_ns) {
      silent = true;
      spdlog::warn("wand link: {} silent for {} ms", port_->describe(), options_.silence_ms);
      std::lock_guard lock(mutex_);
      ++stats_.silences;
      stats_.silent = true;
    }
  }
}

void WandLinkEventSource::dispatch(std::vector<WandLinkMessage>& msgs) {
  std::uint64_t hb = 0, imu = 0, btn = 0;
  for (auto& m : msgs) {
    if (auto* e = std::get_if<ButtonEvent>(&m)) {
      ++btn;
      if (e->action == ButtonAction::Press) {
        held_.insert(e->button);
      } else {
        held_.erase(e->button);
      }
      sink_->push_event(*e);
    } else if (auto* q = std::get_if<ImuOrientation>(&m)) {
      ++imu;
      if (options_.on_imu) options_.on_imu(*q);
    } else {
      ++hb;
    }
  }
  std::lock_guard lock(mutex_);
  stats_.heartbeats += hb;
  stats_.imu_samples += imu;
  stats_.button_events += btn;
  stats_.parser = parser_.counters();
  if (!parser_.last_error().empty()) stats_.last_error = parser_.last_error();
}

void WandLinkEventSource::release_held(std::int64_t now_ns) {
  for (const auto& name : held_) {
    spdlog::warn("wand link: releasing held button '{}' after the port vanished", name);
    sink_->push_event(ButtonEvent{now_ns, name, ButtonAction::Release});
  }
  held_.clear();
}

std::unique_ptr<WandLinkEventSource> make_fd_wand_link_source(SerialOptions options) {
  auto port = std::make_unique<FdPort>(options.port, options.baud);
  return std::make_unique<WandLinkEventSource>(std::move(port), std::move(options));
}

}  // namespace wandrec::drivers
