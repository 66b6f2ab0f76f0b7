// SPDX-License-Identifier: MIT
// HIL probe, gpio group: runs inside the guest against a gpio-sim chip
// (groups/gpio.sh): line 0 "record" and line 2 "mark" are buttons driven from
// outside through sysfs `pull` (pull-up = released, pull-down = pressed, as a
// button to ground with a pull-up), line 1 "led" is the status LED output,
// read back through sysfs `value`. Exercises GpioEventSource (both-edge
// events, software debounce on kernel timestamps, active-low) and GpioLed
// (blink pattern per recorder state) through libgpiod on the real gpiolib.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

extern char** environ;

#include "daemon/control_client.hpp"
#include "tests/hil/hil_util.hpp"

#ifdef HIL_HAVE_GPIOD
#include "drivers/gpio/gpio_buttons.hpp"
#include "drivers/gpio/gpio_led.hpp"
#include "drivers/gpio/led_pattern.hpp"
#define HIL_GPIO 1
#endif

namespace {

using namespace std::chrono_literals;
using wandrec::hil::now_ns;

class GpioSim : public ::testing::Test {
 protected:
  void SetUp() override {
#ifndef HIL_GPIO
    GTEST_SKIP() << "wandrec_gpio built without libgpiod (WANDREC_WITH_GPIOD=OFF)";
#endif
    const auto chip = wandrec::hil::env("WANDREC_HIL_GPIO_CHIP");
    const auto sysfs = wandrec::hil::env("WANDREC_HIL_GPIO_SYSFS");
    if (!chip || !sysfs) GTEST_SKIP() << "no gpio-sim chip given: not in the HIL guest";
    chip_ = *chip;
    sysfs_ = *sysfs;
    release(0);
    release(2);
  }
  void pull(int line, bool up) {
    wandrec::hil::write_sysfs(sysfs_ + "/sim_gpio" + std::to_string(line) + "/pull",
                              up ? "pull-up" : "pull-down");
  }
  void press(int line) {
    pull(line, false);
  }
  void release(int line) {
    pull(line, true);
  }
  int value(int line) {
    return std::stoi(
        wandrec::hil::read_file(sysfs_ + "/sim_gpio" + std::to_string(line) + "/value"));
  }
#ifdef HIL_GPIO
  wandrec::drivers::GpioButtonOptions button(const std::string& name, int line, int debounce_ms) {
    wandrec::drivers::GpioButtonOptions b;
    b.button = name;
    b.chip = chip_;
    b.line = line;
    b.active_low = true;
    b.bias = wandrec::drivers::GpioBias::PullUp;
    b.debounce_ms = debounce_ms;
    return b;
  }
#endif
  std::string chip_, sysfs_;
};

TEST_F(GpioSim, PressAndReleaseArriveWithKernelTimestamps) {
#ifdef HIL_GPIO
  using wandrec::drivers::ButtonAction;
  wandrec::drivers::GpioEventSource src({button("record", 0, 10), button("mark", 2, 10)});
  wandrec::hil::EventCollector events;
  src.start(events);
  const std::int64_t t0 = now_ns();
  press(0);
  const std::int64_t t1 = now_ns();
  ASSERT_TRUE(events.wait_for(1, 2s)) << "no event after pulling the record line low";
  std::this_thread::sleep_for(30ms);
  const std::int64_t t2 = now_ns();
  release(0);
  const std::int64_t t3 = now_ns();
  ASSERT_TRUE(events.wait_for(2, 2s)) << "no event after releasing the record line";
  press(2);
  release(2);  // faster than the debounce: must not show up
  std::this_thread::sleep_for(100ms);
  const auto st = src.stats();
  src.stop();
  const auto e = events.events();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].button, "record");
  EXPECT_EQ(e[0].action, ButtonAction::Press);
  EXPECT_EQ(e[1].button, "record");
  EXPECT_EQ(e[1].action, ButtonAction::Release);
  // a debounced transition carries the kernel's time of its first edge
  EXPECT_GE(e[0].timestamp_ns, t0);
  EXPECT_LE(e[0].timestamp_ns, t1);
  EXPECT_GE(e[1].timestamp_ns, t2);
  EXPECT_LE(e[1].timestamp_ns, t3);
  EXPECT_EQ(st.edges, 4u);
  EXPECT_EQ(st.presses, 1u);
  EXPECT_EQ(st.releases, 1u);
#endif
}

TEST_F(GpioSim, DebounceHoldsAgainstABurstOfBounces) {
#ifdef HIL_GPIO
  using wandrec::drivers::ButtonAction;
  constexpr int kDebounceMs = 60;
  wandrec::drivers::GpioEventSource src({button("record", 0, kDebounceMs)});
  wandrec::hil::EventCollector events;
  src.start(events);
  // A burst of 9 edges ending low (pressed), then one ending high, then a
  // glitch that returns to high: one press, one release, nothing.
  std::int64_t max_gap = 0;
  auto burst = [&](int edges, bool first_up) {
    std::int64_t last = now_ns();
    const std::int64_t first = last;
    for (int i = 0; i < edges; ++i) {
      pull(0, (i % 2 == 0) == first_up);
      const std::int64_t t = now_ns();
      max_gap = std::max(max_gap, t - last);
      last = t;
    }
    return first;
  };
  const std::int64_t p0 = burst(9, false);
  const std::int64_t p1 = now_ns();
  std::this_thread::sleep_for(std::chrono::milliseconds(4 * kDebounceMs));
  const std::int64_t r0 = burst(9, true);
  const std::int64_t r1 = now_ns();
  std::this_thread::sleep_for(std::chrono::milliseconds(4 * kDebounceMs));
  burst(2, false);
  std::this_thread::sleep_for(std::chrono::milliseconds(4 * kDebounceMs));
  const auto st = src.stats();
  src.stop();
  if (max_gap >= kDebounceMs * 1'000'000LL / 2)
    GTEST_SKIP() << "the emulated machine took " << max_gap / 1'000'000
                 << " ms between two sysfs writes: no burst shorter than the debounce";
  EXPECT_EQ(st.edges, 20u) << "the kernel reported a different number of raw edges";
  const auto e = events.events();
  ASSERT_EQ(e.size(), 2u) << "bounces leaked through the debounce";
  EXPECT_EQ(e[0].action, ButtonAction::Press);
  EXPECT_EQ(e[1].action, ButtonAction::Release);
  EXPECT_GE(e[0].timestamp_ns, p0);  // stamped at the burst's first edge
  EXPECT_LE(e[0].timestamp_ns, p1);
  EXPECT_GE(e[1].timestamp_ns, r0);
  EXPECT_LE(e[1].timestamp_ns, r1);
#endif
}

#ifdef HIL_GPIO
// Distance in ms from `t` to the nearest level change of the pattern.
std::int64_t distance_to_edge(wandrec::drivers::LedState s, std::int64_t t) {
  const auto steps = wandrec::drivers::led_pattern(s);
  const std::int64_t period = wandrec::drivers::led_period_ms(s);
  const std::int64_t pos = t % period;
  std::int64_t best = period, at = 0;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const auto& next = steps[(i + 1) % steps.size()];
    at += steps[i].ms;
    if (next.lit != steps[i].lit) {
      best = std::min(
          {best, std::abs(pos - at), std::abs(pos - at + period), std::abs(pos - at - period)});
    }
  }
  return best;
}
#endif

TEST_F(GpioSim, LedLineFollowsTheStatePattern) {
#ifdef HIL_GPIO
  using wandrec::drivers::LedState;
  constexpr std::int64_t kToleranceMs = 50;  // thread wake-up under emulation, busy host
  wandrec::drivers::GpioLedOptions o;
  o.chip = chip_;
  o.line = 1;
  {
    wandrec::drivers::GpioLed led(o, LedState::Idle);
    for (LedState s : {LedState::Recording, LedState::Processing, LedState::Uploading,
                       LedState::Error, LedState::Idle}) {
      led.set_state(s);
      const std::int64_t t_set = now_ns();
      const std::int64_t span =
          std::max<std::int64_t>(300, wandrec::drivers::led_period_ms(s) + 100);
      int lit = 0, dark = 0, wrong = 0, samples = 0;
      for (std::int64_t t = 0; t < span; t = (now_ns() - t_set) / 1'000'000) {
        const int v = value(1);
        const std::int64_t t_ms = (now_ns() - t_set) / 1'000'000;
        ++samples;
        // decidable: away from the pattern's edges and from the state change
        if (t_ms > kToleranceMs && distance_to_edge(s, t_ms) > kToleranceMs) {
          const bool want = wandrec::drivers::led_lit_at(s, t_ms);
          if (v != (want ? 1 : 0)) ++wrong;
          (want ? lit : dark) += 1;
        }
        std::this_thread::sleep_for(3ms);
      }
      SCOPED_TRACE(wandrec::drivers::to_string(s));
      // A busy host can stall the LED thread now and then: a few stray
      // samples are tolerated, a wrong or missing pattern is not.
      const int decidable = lit + dark;
      EXPECT_LE(wrong, std::max(1, decidable / 12))
          << "of " << decidable << " decidable samples, " << wrong << " disagree with the pattern";
      EXPECT_GE(decidable, s == LedState::Uploading ? 1 : 5)
          << "too few decidable samples (of " << samples << ")";
      // the slow 1 Hz blink: the comparison must have covered both levels
      // (the 4 Hz and error flashes leave only short decidable windows)
      if (s == LedState::Processing) {
        EXPECT_GT(lit, 0);
        EXPECT_GT(dark, 0);
      }
    }
    led.set_state(LedState::Recording);
    EXPECT_TRUE(wandrec::hil::wait_until([&] { return value(1) == 1; }, 1s));
  }
  EXPECT_EQ(value(1), 0) << "the LED stays lit after GpioLed is gone";
#endif
}

// The daemon itself on the same lines: wandrecd with [buttons.gpio] on the
// simulated chip, [led] on the LED line and vivid's webcam as the camera.
// A short press of the record line starts a take (session.json "recording",
// LED steady on), two presses of the mark line open and close a section
// (2 marks), a second record press stops the take; a record press held past
// long_press_ms discards the next take ("cancelled").
TEST_F(GpioSim, ButtonLinesDriveTakesInWandrecd) {
  const auto camera = wandrec::hil::env("WANDREC_HIL_VIVID_CAPTURE");
  if (!camera) GTEST_SKIP() << "no vivid camera in this guest";
  namespace fs = std::filesystem;
  const fs::path work = "/tmp/wandrecd-gpio";  // the guest's own (overlay) /tmp
  fs::remove_all(work);
  fs::create_directories(work);
  {
    std::ofstream c(work / "wandrec.toml");
    c << "[daemon]\nspool_dir = \"" << (work / "spool").string() << "\"\ncontrol_socket = \""
      << (work / "control.sock").string() << "\"\n"
      << "[camera]\nsource = \"v4l2\"\n[camera.v4l2]\ndevice = \"" << *camera
      << "\"\nformat = \"YUYV\"\nwidth = 640\nheight = 480\nfps = 0\n"
      << "[tracker]\ncube = \"" WANDREC_SOURCE_DIR
         "/config/cube-50mm.toml\"\ncamera = \"" WANDREC_SOURCE_DIR
         "/config/camera-640x480.toml\"\n"
      << "[buttons]\nsource = \"gpio\"\n[buttons.gpio]\nchip = \"" << chip_
      << "\"\ndebounce_ms = 10\nrecord = { line = 0 }\nmark = { line = 2 }\ncancel = { line = 3 }\n"
      << "[led]\nchip = \"" << chip_ << "\"\nline = 1\n"
      << "[server]\nhost = \"127.0.0.1\"\nport = 9\n";  // nothing listens: uploads wait
  }
  release(3);
  const std::string log = wandrec::hil::results_dir().empty()
                              ? (work / "wandrecd.log").string()
                              : wandrec::hil::results_dir() + "/wandrecd.log";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  const std::string cfg = (work / "wandrec.toml").string();
  std::vector<char*> argv{const_cast<char*>(WANDREC_HIL_WANDRECD), const_cast<char*>("--config"),
                          const_cast<char*>(cfg.c_str()), nullptr};
  pid_t pid = -1;
  ASSERT_EQ(posix_spawn(&pid, WANDREC_HIL_WANDRECD, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  auto exited = [&] { return waitpid(pid, nullptr, WNOHANG) == pid; };
  // session id -> session.json of every session in the spool
  auto sessions = [&] {
    std::map<std::string, nlohmann::json> out;
    std::error_code ec;
    for (const auto& d : fs::directory_iterator(work / "spool" / "sessions", ec)) {
      try {
        out[d.path().filename().string()] =
            nlohmann::json::parse(wandrec::hil::read_file((d.path() / "session.json").string()));
      } catch (const std::exception&) {
        out[d.path().filename().string()] = nlohmann::json::object();  // being written
      }
    }
    return out;
  };
  auto status_of = [&](const std::string& id) {
    const auto all = sessions();
    const auto it = all.find(id);
    return it == all.end() ? std::string() : it->second.value("status", "");
  };
  // waits for a take that was not there before (`known` sessions)
  auto new_take = [&](std::size_t known, std::chrono::seconds timeout) {
    std::string id;
    wandrec::hil::wait_until(
        [&] {
          const auto all = sessions();
          if (all.size() <= known) return false;
          for (const auto& [k, j] : all)
            if (j.value("status", "") == "recording") id = k;
          return !id.empty();
        },
        timeout);
    return id;
  };
  // A short press of the record line; returns how long the line was held
  // at most (the guest may be descheduled during the sleep).
  auto click = [&] {
    const auto t0 = std::chrono::steady_clock::now();
    press(0);
    std::this_thread::sleep_for(150ms);
    release(0);
    return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() -
                                                                 t0);
  };
  auto steady_on = [&](std::chrono::milliseconds span) {
    const auto end = std::chrono::steady_clock::now() + span;
    while (std::chrono::steady_clock::now() < end) {
      if (value(1) != 1) return false;
      std::this_thread::sleep_for(5ms);
    }
    return true;
  };
  // Ready = the control socket answers: wandrecd serves it only once its
  // buttons and camera are live (the socket file itself exists earlier).
  nlohmann::json ready_reply;
  const bool up = wandrec::hil::wait_until(
      [&] {
        if (exited()) return true;
        try {
          ready_reply =
              wandrec::daemon::control_request(work / "control.sock", {{"cmd", "status"}}, 1s);
          return true;
        } catch (const std::exception&) {
          return false;
        }
      },
      60s);
  const bool running = up && !exited();
  EXPECT_TRUE(running) << "wandrecd did not come up (see wandrecd.log)";
  // the presses and what they must do (an ASSERT leaves the lambda, and
  // wandrecd is still stopped below)
  auto takes = [&] {
    click();
    const std::int64_t t_press = now_ns();
    // generous: the emulated guest tracks every frame in software
    const std::string first = new_take(0, 45s);
    ASSERT_FALSE(first.empty()) << "the record press did not start a take";
    std::cout << "take started " << (now_ns() - t_press) / 1'000'000 << " ms after the press\n";
    EXPECT_TRUE(wandrec::hil::wait_until([&] { return value(1) == 1; }, 3s));
    EXPECT_TRUE(steady_on(400ms)) << "the LED is not steady on while recording";
    // the mark line opens and closes a smoothing section
    for (int i = 0; i < 2; ++i) {
      press(2);
      std::this_thread::sleep_for(150ms);
      release(2);
      std::this_thread::sleep_for(300ms);
    }
    const std::chrono::milliseconds held = click();
    EXPECT_TRUE(wandrec::hil::wait_until(
        [&] {
          const auto st = status_of(first);
          return !st.empty() && st != "recording";
        },
        45s))
        << "the second press did not end the take (status " << status_of(first) << ")";
    std::cout << "take ended " << (now_ns() - t_press) / 1'000'000
              << " ms after the first press (the press held at most " << held.count() << " ms)\n";
    // Held for less than long_press_ms (800 ms) for sure: a plain stop.
    // A guest descheduled past it during the sleep made it a long press.
    if (held < 800ms) {
      EXPECT_NE(status_of(first), "cancelled");
    }
    EXPECT_EQ(sessions()[first].value("marks", -1), 2) << sessions()[first].dump();
    EXPECT_FALSE(steady_on(2500ms)) << "the LED stays steady on after the take";
    // a take ended by a long press (held past long_press_ms, 800 ms) is discarded
    click();
    const std::string second = new_take(1, 45s);
    ASSERT_FALSE(second.empty()) << "the third press did not start a take";
    // a pause a hand makes (a release and press within the 10 ms debounce
    // window would be one bouncing contact, never released)
    std::this_thread::sleep_for(300ms);
    press(0);
    std::this_thread::sleep_for(1200ms);
    release(0);
    EXPECT_TRUE(wandrec::hil::wait_until([&] { return status_of(second) == "cancelled"; }, 45s))
        << "the long press did not cancel the take (status " << status_of(second) << ")";
  };
  if (running) {
    EXPECT_EQ(ready_reply.value("state", ""), "idle") << ready_reply.dump();
    EXPECT_TRUE(sessions().empty()) << "a take exists before any press";
    takes();
    kill(pid, SIGTERM);
  }
  int status = 0;
  if (!wandrec::hil::wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; }, 20s)) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    ADD_FAILURE() << "wandrecd did not exit on SIGTERM";
  }
  ASSERT_TRUE(running) << "wandrecd did not come up; its log:\n" << wandrec::hil::read_file(log);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "wandrecd exit status " << status << "; log:\n"
      << wandrec::hil::read_file(log);
}

}  // namespace
