// SPDX-License-Identifier: MIT
// The pure parts of the GPIO back end: debounce against bounce bursts, the
// LED pattern table, and the [buttons.gpio] / [led] option parsing.
#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "common/toml_reader.hpp"
#include "drivers/gpio/debounce.hpp"
#include "drivers/gpio/gpio_options.hpp"
#include "drivers/gpio/led_pattern.hpp"
#include "tests/support/config_errors.hpp"

using namespace wandrec::drivers;

namespace {
constexpr std::int64_t ms = 1'000'000;

// Feeds edges (time, level) and then a final on_time; collects transitions.
std::vector<Debouncer::Transition> run(Debouncer& d,
                                       const std::vector<std::pair<std::int64_t, bool>>& edges,
                                       std::int64_t end) {
  std::vector<Debouncer::Transition> out;
  for (auto [t, level] : edges) {
    if (auto tr = d.on_edge(t, level)) out.push_back(*tr);
  }
  if (auto tr = d.on_time(end)) out.push_back(*tr);
  return out;
}
}  // namespace

TEST(Debounce, BurstOfBouncesGivesOnePressStampedAtFirstEdge) {
  Debouncer d(5 * ms, false);
  // Contact closes at 100 ms and bounces 8 times within 3.2 ms, then stays closed.
  std::vector<std::pair<std::int64_t, bool>> e;
  bool level = true;
  for (int i = 0; i < 9; ++i, level = !level) e.emplace_back(100 * ms + i * 400'000, level);
  ASSERT_TRUE(e.back().second);  // ends closed
  auto tr = run(d, e, 200 * ms);
  ASSERT_EQ(tr.size(), 1u);
  EXPECT_EQ(tr[0].timestamp_ns, 100 * ms);
  EXPECT_TRUE(tr[0].level);
  EXPECT_TRUE(d.level());
}

TEST(Debounce, PressAndReleaseEachBouncing) {
  Debouncer d(5 * ms, false);
  auto tr = run(d,
                {{10 * ms, true},
                 {11 * ms, false},
                 {12 * ms, true},  // press bursts
                 {300 * ms, false},
                 {301 * ms, true},
                 {302 * ms, false}},  // release bursts
                400 * ms);
  ASSERT_EQ(tr.size(), 2u);
  EXPECT_EQ(tr[0].timestamp_ns, 10 * ms);
  EXPECT_TRUE(tr[0].level);
  EXPECT_EQ(tr[1].timestamp_ns, 300 * ms);
  EXPECT_FALSE(tr[1].level);
}

TEST(Debounce, GlitchShorterThanWindowIsIgnored) {
  Debouncer d(5 * ms, false);
  auto tr = run(d, {{10 * ms, true}, {12 * ms, false}}, 100 * ms);
  EXPECT_TRUE(tr.empty());
  EXPECT_FALSE(d.level());
  EXPECT_FALSE(d.deadline().has_value());
}

TEST(Debounce, DeadlineIsLastEdgePlusWindowAndNotBefore) {
  Debouncer d(5 * ms, false);
  EXPECT_FALSE(d.on_edge(10 * ms, true));
  EXPECT_FALSE(d.on_edge(13 * ms, false));
  EXPECT_FALSE(d.on_edge(14 * ms, true));
  ASSERT_TRUE(d.deadline());
  EXPECT_EQ(*d.deadline(), 19 * ms);
  EXPECT_FALSE(d.on_time(19 * ms - 1));  // one ns early: still pending
  auto tr = d.on_time(19 * ms);
  ASSERT_TRUE(tr);
  EXPECT_EQ(tr->timestamp_ns, 10 * ms);
}

TEST(Debounce, NextEdgeCompletesASettledTransitionWithoutTimer) {
  // No on_time call between: the release edge itself proves the press settled.
  Debouncer d(5 * ms, false);
  EXPECT_FALSE(d.on_edge(10 * ms, true));
  auto tr = d.on_edge(50 * ms, false);
  ASSERT_TRUE(tr);
  EXPECT_TRUE(tr->level);
  EXPECT_EQ(tr->timestamp_ns, 10 * ms);
  auto rel = d.on_time(55 * ms);
  ASSERT_TRUE(rel);
  EXPECT_FALSE(rel->level);
  EXPECT_EQ(rel->timestamp_ns, 50 * ms);
}

TEST(Debounce, RepeatedEdgeOfSameLevelIsNoChange) {
  Debouncer d(5 * ms, true);
  auto tr = run(d, {{10 * ms, true}, {20 * ms, true}}, 100 * ms);
  EXPECT_TRUE(tr.empty());
  EXPECT_TRUE(d.level());
}

TEST(Debounce, ZeroWindowPassesEveryEdge) {
  Debouncer d(0, false);
  std::vector<Debouncer::Transition> out;
  for (int i = 0; i < 4; ++i) {
    if (auto t = d.on_edge(i * ms, i % 2 == 0)) out.push_back(*t);
    if (auto t = d.on_time(i * ms)) out.push_back(*t);
  }
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[3].timestamp_ns, 3 * ms);
  EXPECT_FALSE(out[3].level);
}

TEST(LedPattern, EveryStateHasADistinctPattern) {
  const LedState all[] = {LedState::Idle, LedState::Recording, LedState::Processing,
                          LedState::Uploading, LedState::Error};
  std::set<std::vector<std::pair<bool, int>>> seen;
  for (LedState s : all) {
    std::vector<std::pair<bool, int>> v;
    for (const auto& step : led_pattern(s)) {
      EXPECT_GT(step.ms, 0);
      v.emplace_back(step.lit, step.ms);
    }
    seen.insert(v);
    EXPECT_EQ(led_state_from_string(to_string(s)), s);
  }
  EXPECT_EQ(seen.size(), 5u);
  EXPECT_THROW(led_state_from_string("busy"), std::invalid_argument);
}

TEST(LedPattern, LevelsAtTimesMatchTheTable) {
  // Idle: lit 0..99 ms of every 2000 ms.
  EXPECT_EQ(led_period_ms(LedState::Idle), 2000);
  EXPECT_TRUE(led_lit_at(LedState::Idle, 0));
  EXPECT_TRUE(led_lit_at(LedState::Idle, 99));
  EXPECT_FALSE(led_lit_at(LedState::Idle, 100));
  EXPECT_TRUE(led_lit_at(LedState::Idle, 4050));
  EXPECT_EQ(led_next_change_ms(LedState::Idle, 40), 60);
  EXPECT_EQ(led_next_change_ms(LedState::Idle, 100), 1900);
  // Recording: always lit.
  for (int t = 0; t < 5000; t += 37) EXPECT_TRUE(led_lit_at(LedState::Recording, t));
  // Processing 1 Hz and uploading 4 Hz: count lit->unlit changes over 10 s.
  auto falls = [](LedState s) {
    int n = 0;
    bool prev = led_lit_at(s, 0);
    for (int t = 1; t <= 10000; ++t) {
      bool now = led_lit_at(s, t);
      if (prev && !now) ++n;
      prev = now;
    }
    return n;
  };
  EXPECT_EQ(falls(LedState::Processing), 10);
  EXPECT_EQ(falls(LedState::Uploading), 40);
  EXPECT_EQ(falls(LedState::Error), 30);  // three flashes per second
  int lit = 0;
  for (int t = 0; t < 1000; ++t) lit += led_lit_at(LedState::Uploading, t);
  EXPECT_EQ(lit, 500);  // 50 % duty
}

TEST(GpioOptions, ButtonsFromTomlWithDefaultsAndOverrides) {
  auto t = wandrec::parse_toml_text(R"([buttons.gpio]
chip = "gpiochip1"
debounce_ms = 8
record = { line = 17 }
mark = { line_name = "GPIO22", active_low = false, bias = "pull-down", debounce_ms = 3 }
)",
                                    "b.toml");
  wandrec::TomlReader root(t, "b.toml");
  auto gpio = root.table("buttons")->table("gpio");
  auto b = gpio_buttons_from_toml(*gpio);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[0].button, "record");
  EXPECT_EQ(b[0].chip, "gpiochip1");
  EXPECT_EQ(b[0].line, 17);
  EXPECT_TRUE(b[0].active_low);
  EXPECT_EQ(b[0].bias, GpioBias::PullUp);
  EXPECT_EQ(b[0].debounce_ms, 8);
  EXPECT_EQ(b[1].button, "mark");
  EXPECT_EQ(b[1].line, -1);
  EXPECT_EQ(b[1].line_name, "GPIO22");
  EXPECT_FALSE(b[1].active_low);
  EXPECT_EQ(b[1].bias, GpioBias::PullDown);
  EXPECT_EQ(b[1].debounce_ms, 3);
  for (const auto& o : b) EXPECT_NO_THROW(o.validate());
}

TEST(GpioOptions, BadButtonConfigNamesKeyAndPlace) {
  auto expect_error = [](const char* text, const char* needle) {
    auto t = wandrec::parse_toml_text(text, "x.toml");
    wandrec::TomlReader root(t, "x.toml");
    auto gpio = root.table("buttons")->table("gpio");
    const std::string e = wandrec::test::config_error_of([&] { gpio_buttons_from_toml(*gpio); });
    EXPECT_NE(e.find(needle), std::string::npos) << e << " (for " << text << ")";
  };
  expect_error("[buttons.gpio]\nrecord = { line = 1, line_name = \"A\" }\n",
               "buttons.gpio.record.line: give line or line_name");
  expect_error("[buttons.gpio]\nrecord = { }\n", "buttons.gpio.record: needs line");
  expect_error("[buttons.gpio]\nbias = \"up\"\n", "x.toml:2:8: buttons.gpio.bias: unknown bias");
  expect_error("[buttons.gpio]\nrecrod = { line = 1 }\n", "recrod");
  expect_error("[buttons.gpio]\nrecord = { line = -4 }\n",
               "buttons.gpio.record.line: must be >= 0");
  expect_error("[buttons.gpio]\ndebounce_ms = 5000\n", "buttons.gpio.debounce_ms");
}

TEST(GpioOptions, LedFromTomlAndValidation) {
  auto t = wandrec::parse_toml_text("[led]\nline = 27\nactive_low = true\n", "l.toml");
  wandrec::TomlReader root(t, "l.toml");
  auto table = root.table("led");
  auto led = gpio_led_from_toml(*table);
  EXPECT_EQ(led.chip, "gpiochip0");
  EXPECT_EQ(led.line, 27);
  EXPECT_TRUE(led.active_low);
  GpioLedOptions none;
  EXPECT_THROW(none.validate(), std::invalid_argument);
  GpioButtonOptions b;
  b.button = "record";
  b.line = 3;
  b.line_name = "X";
  EXPECT_THROW(b.validate(), std::invalid_argument);
}
