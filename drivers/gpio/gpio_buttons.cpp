// SPDX-License-Identifier: MIT
#include "drivers/gpio/gpio_buttons.hpp"

#include <poll.h>
#include <spdlog/spdlog.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <gpiod.hpp>
#include <stdexcept>

#include "drivers/clock.hpp"
#include "drivers/gpio/debounce.hpp"
#include "drivers/gpio/gpio_lines.hpp"

namespace wandrec::drivers {

struct GpioEventSource::Line {
  GpioButtonOptions options;
  gpiod::line line;
  int fd = -1;
  Debouncer debouncer;
};

GpioEventSource::GpioEventSource(std::vector<GpioButtonOptions> buttons)
    : options_(std::move(buttons)) {
  if (options_.empty()) throw std::invalid_argument("buttons.gpio: no buttons configured");
  for (const auto& b : options_) b.validate();
}

GpioEventSource::~GpioEventSource() {
  stop();
}

std::string GpioEventSource::describe() const {
  std::string s = "GPIO buttons";
  for (const auto& b : options_) s += "; " + b.describe();
  return s;
}

GpioButtonStats GpioEventSource::stats() const {
  return {edges_, presses_, releases_};
}

void GpioEventSource::start(EventSink& sink) {
  if (thread_.joinable()) throw std::logic_error("GpioEventSource: already started");
  lines_.clear();
  for (const auto& b : options_) {
    gpiod::line l = gpio_detail::find_gpio_line("button " + b.button, b.chip, b.line, b.line_name);
    gpiod::line_request req{"wandrecd", gpiod::line_request::EVENT_BOTH_EDGES,
                            gpio_detail::gpio_flags(b.active_low, b.bias)};
    int fd = -1;
    bool level = false;
    try {
      l.request(req);
      fd = l.event_get_fd();
      level = l.get_value() != 0;
    } catch (const std::exception& e) {
      lines_.clear();
      throw std::runtime_error("button " + b.button + ": " + b.describe() +
                               ": cannot request line: " + e.what());
    }
    const std::int64_t window = static_cast<std::int64_t>(b.debounce_ms) * 1'000'000;
    lines_.push_back(std::make_unique<Line>(Line{b, l, fd, Debouncer(window, level)}));
    spdlog::info("gpio: {} requested, level now {}", b.describe(), level ? "active" : "inactive");
  }
  sink_ = &sink;
  thread_ = std::thread([this] { run(); });
}

void GpioEventSource::stop() {
  if (thread_.joinable()) {
    stop_.request();
    thread_.join();
    stop_.reset();
  }
  for (auto& l : lines_) {
    try {
      l->line.release();
    } catch (const std::exception&) {
      // releasing a line of a vanished chip: nothing left to free
    }
  }
  lines_.clear();
  sink_ = nullptr;
}

void GpioEventSource::run() {
  std::vector<pollfd> fds;
  for (const auto& l : lines_) fds.push_back({l->fd, POLLIN, 0});
  fds.push_back({stop_.fd(), POLLIN, 0});
  auto report = [this](const Line& l, const Debouncer::Transition& t) {
    (t.level ? presses_ : releases_)++;
    sink_->push_event(ButtonEvent{t.timestamp_ns, l.options.button,
                                  t.level ? ButtonAction::Press : ButtonAction::Release});
  };
  while (!stop_.requested()) {
    // Sleep until an edge, stop, or the earliest debounce deadline.
    int timeout_ms = -1;
    const std::int64_t now = monotonic_ns();
    for (const auto& l : lines_) {
      if (auto d = l->debouncer.deadline()) {
        const auto ms =
            static_cast<int>(std::max<std::int64_t>(0, (*d - now + 999'999) / 1'000'000));
        timeout_ms = timeout_ms < 0 ? ms : std::min(timeout_ms, ms);
      }
    }
    const int r = ::poll(fds.data(), fds.size(), timeout_ms);
    if (r < 0 && errno != EINTR) {
      spdlog::error("gpio: poll failed: {}; buttons stop", std::strerror(errno));
      sink_->end_of_stream(std::string("gpio poll: ") + std::strerror(errno));
      return;
    }
    if (stop_.requested()) return;
    for (std::size_t i = 0; i < lines_.size(); ++i) {
      Line& l = *lines_[i];
      if (fds[i].revents & (POLLERR | POLLHUP | POLLNVAL)) {
        spdlog::error("gpio: {}: line lost; this button is ignored from now on",
                      l.options.describe());
        fds[i].fd = -1;  // poll skips negative fds
        continue;
      }
      if (!(fds[i].revents & POLLIN)) continue;
      std::vector<gpiod::line_event> events;
      try {
        events = l.line.event_read_multiple();
      } catch (const std::exception& e) {
        spdlog::warn("gpio: {}: reading events: {}", l.options.describe(), e.what());
        continue;
      }
      const std::int64_t received = monotonic_ns();
      for (const auto& e : events) {
        ++edges_;
        const bool level = e.event_type == gpiod::line_event::RISING_EDGE;
        // Kernels before 5.7 stamp v1 events with CLOCK_REALTIME: far from
        // our monotonic clock, so use the receive time instead.
        std::int64_t t_ns = e.timestamp.count();
        if (t_ns > received || received - t_ns > 10'000'000'000) t_ns = received;
        if (auto t = l.debouncer.on_edge(t_ns, level)) report(l, *t);
      }
    }
    const std::int64_t after = monotonic_ns();
    for (auto& l : lines_) {
      if (auto t = l->debouncer.on_time(after)) report(*l, *t);
    }
  }
}

}  // namespace wandrec::drivers
