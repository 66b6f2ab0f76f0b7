// SPDX-License-Identifier: MIT
#pragma once
// Blink patterns of the status LED, one per recorder state, and the pure
// function that says whether the LED is lit at a time into the pattern.
//
//   idle        short blip every 2 s       (alive, waiting)
//   recording   steady on                  (a take is being recorded)
//   processing  1 Hz, 50 % duty            (cleaning / keyframing)
//   uploading   4 Hz, 50 % duty            (pushing to the server)
//   error       three quick flashes a second (needs attention)
//
// Patterns are tables of (lit, duration) steps repeated forever.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "drivers/status_led.hpp"

namespace wandrec::drivers {

struct LedStep {
  bool lit;
  std::int32_t ms;
};

// The pattern of a state; the span refers to static storage.
std::span<const LedStep> led_pattern(LedState state);
// Period of a pattern (sum of its steps) in ms.
std::int64_t led_period_ms(LedState state);
// Whether the LED is lit `t_ms` after the pattern started (t_ms >= 0).
bool led_lit_at(LedState state, std::int64_t t_ms);
// Milliseconds from `t_ms` until the level may next change (>= 1).
std::int64_t led_next_change_ms(LedState state, std::int64_t t_ms);

std::string to_string(LedState state);
// "idle" | "recording" | "processing" | "uploading" | "error"; throws
// std::invalid_argument otherwise.
LedState led_state_from_string(std::string_view name);

}  // namespace wandrec::drivers
