// SPDX-License-Identifier: MIT
#include "drivers/gpio/led_pattern.hpp"

#include <array>
#include <stdexcept>

namespace wandrec::drivers {
namespace {
constexpr std::array<LedStep, 2> kIdle{{{true, 100}, {false, 1900}}};
constexpr std::array<LedStep, 1> kRecording{{{true, 1000}}};
constexpr std::array<LedStep, 2> kProcessing{{{true, 500}, {false, 500}}};
constexpr std::array<LedStep, 2> kUploading{{{true, 125}, {false, 125}}};
constexpr std::array<LedStep, 6> kError{
    {{true, 100}, {false, 100}, {true, 100}, {false, 100}, {true, 100}, {false, 500}}};
}  // namespace

std::span<const LedStep> led_pattern(LedState state) {
  switch (state) {
    case LedState::Idle: return kIdle;
    case LedState::Recording: return kRecording;
    case LedState::Processing: return kProcessing;
    case LedState::Uploading: return kUploading;
    case LedState::Error: return kError;
  }
  return kError;
}

std::int64_t led_period_ms(LedState state) {
  std::int64_t p = 0;
  for (const auto& s : led_pattern(state)) p += s.ms;
  return p;
}

namespace {
// Index of the step active at t and the time left in it.
std::pair<std::size_t, std::int64_t> locate(LedState state, std::int64_t t_ms) {
  const auto steps = led_pattern(state);
  std::int64_t t = t_ms % led_period_ms(state);
  if (t < 0) t += led_period_ms(state);
  for (std::size_t i = 0; i < steps.size(); ++i) {
    if (t < steps[i].ms) return {i, steps[i].ms - t};
    t -= steps[i].ms;
  }
  return {0, steps[0].ms};
}
}  // namespace

bool led_lit_at(LedState state, std::int64_t t_ms) {
  return led_pattern(state)[locate(state, t_ms).first].lit;
}

std::int64_t led_next_change_ms(LedState state, std::int64_t t_ms) {
  return locate(state, t_ms).second;
}

std::string to_string(LedState state) {
  switch (state) {
    case LedState::Idle: return "idle";
    case LedState::Recording: return "recording";
    case LedState::Processing: return "processing";
    case LedState::Uploading: return "uploading";
    case LedState::Error: return "error";
  }
  return "error";
}

LedState led_state_from_string(std::string_view name) {
  for (LedState s : {LedState::Idle, LedState::Recording, LedState::Processing, LedState::Uploading,
                     LedState::Error}) {
    if (name == to_string(s)) return s;
  }
  throw std::invalid_argument("unknown LED state '" + std::string(name) +
                              "' (idle, recording, processing, uploading, error)");
}

}  // namespace wandrec::drivers
