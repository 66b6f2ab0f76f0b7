// SPDX-License-Identifier: MIT
#include "drivers/gpio/gpio_led.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <gpiod.hpp>

#include "drivers/gpio/gpio_lines.hpp"

namespace wandrec::drivers {

GpioLed::GpioLed(GpioLedOptions options, LedState initial)
    : options_(std::move(options)), state_(initial) {
  options_.validate();
  auto l = gpio_detail::find_gpio_line("led", options_.chip, options_.line, options_.line_name);
  try {
    l.request({"wandrecd", gpiod::line_request::DIRECTION_OUTPUT,
               gpio_detail::gpio_flags(options_.active_low, GpioBias::AsIs)},
              0);
  } catch (const std::exception& e) {
    throw std::runtime_error(options_.describe() + ": cannot request line: " + e.what());
  }
  line_ = std::make_unique<gpiod::line>(l);
  spdlog::info("gpio: {} requested, state {}", options_.describe(), to_string(initial));
  thread_ = std::thread([this] { run(); });
}

GpioLed::~GpioLed() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
  try {
    line_->set_value(0);
    line_->release();
  } catch (const std::exception&) {
    // chip gone: nothing to turn off
  }
}

void GpioLed::set_state(LedState state) {
  {
    std::lock_guard lock(mutex_);
    if (state == state_) return;
    state_ = state;
    changed_ = true;
  }
  cv_.notify_all();
}

LedState GpioLed::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

void GpioLed::run() {
  using clock = std::chrono::steady_clock;
  std::unique_lock lock(mutex_);
  auto start = clock::now();
  int written = -1;
  bool warned = false;
  while (!stopping_) {
    const auto t_ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(clock::now() - start).count();
    const int lit = led_lit_at(state_, t_ms) ? 1 : 0;
    if (lit != written) {
      try {
        line_->set_value(lit);
        written = lit;
      } catch (const std::exception& e) {
        if (!warned) spdlog::warn("gpio: {}: {}", options_.describe(), e.what());
        warned = true;
      }
    }
    const auto wait = std::chrono::milliseconds(led_next_change_ms(state_, t_ms));
    cv_.wait_for(lock, wait, [this] { return stopping_ || changed_; });
    if (changed_) {
      changed_ = false;
      start = clock::now();
    }
  }
}

}  // namespace wandrec::drivers
