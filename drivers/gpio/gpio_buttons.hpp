// SPDX-License-Identifier: MIT
#pragma once
// GpioEventSource: push buttons on GPIO lines (libgpiod 1.6, both-edge
// events), debounced in software on the kernel's event timestamps
// (debounce.hpp), reported as raw Press/Release of named buttons.
//
// Ownership and threads: start() requests every line (throws
// std::runtime_error naming the button, chip and line when one cannot be
// had) and spawns one thread that polls all event fds; the sink is called on
// it. stop() joins the thread and releases the lines; after it returns no
// callback runs. The initial level of each line is read at start and not
// reported (a button held at start is reported on its release only).
#include <atomic>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "drivers/event_source.hpp"
#include "drivers/gpio/gpio_options.hpp"
#include "drivers/stop_signal.hpp"

namespace wandrec::drivers {

struct GpioButtonStats {
  std::uint64_t edges = 0;    // raw kernel events
  std::uint64_t presses = 0;  // debounced
  std::uint64_t releases = 0;
};

class GpioEventSource final : public EventSource {
 public:
  // Validates every option (std::invalid_argument); opens nothing yet.
  explicit GpioEventSource(std::vector<GpioButtonOptions> buttons);
  ~GpioEventSource() override;
  GpioEventSource(const GpioEventSource&) = delete;
  GpioEventSource& operator=(const GpioEventSource&) = delete;

  void start(EventSink& sink) override;
  void stop() override;
  std::string describe() const override;
  GpioButtonStats stats() const;

 private:
  struct Line;
  void run();

  std::vector<GpioButtonOptions> options_;
  std::vector<std::unique_ptr<Line>> lines_;
  EventSink* sink_ = nullptr;
  std::thread thread_;
  StopSignal stop_;
  std::atomic<std::uint64_t> edges_{0}, presses_{0}, releases_{0};
};

}  // namespace wandrec::drivers
