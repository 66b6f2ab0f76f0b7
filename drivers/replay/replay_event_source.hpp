// SPDX-License-Identifier: MIT
#pragma once
// ReplayEventSource: plays an events file as buttons. events.csv has the
// header "t,button,action" and rows like "1.20,record,press": t in seconds
// (non-decreasing, same time base as the frames of the same recording),
// button a name of [a-z0-9_-], action "press" or "release".
//
// Bad input: the constructor reads and checks the whole file (the rules of
// common/csv_reader.hpp) and throws InputError "events.csv:line:column: ..."
// on the first bad field.
//
// Threads: start() launches the event thread, which calls the sink; stop()
// joins it. After the last event the sink gets end_of_stream().
#include <atomic>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "drivers/event_source.hpp"
#include "drivers/replay/replay_clock.hpp"

namespace wandrec::drivers {

struct ReplayEvent {
  double t = 0.0;
  std::string button;
  ButtonAction action = ButtonAction::Press;
};

// Reads and checks an events file (the constructor's parser, usable alone).
std::vector<ReplayEvent> read_events_csv(const std::filesystem::path& path);

class ReplayEventSource final : public EventSource {
 public:
  ReplayEventSource(std::filesystem::path file, std::shared_ptr<ReplayClock> clock);
  ~ReplayEventSource() override;
  ReplayEventSource(const ReplayEventSource&) = delete;
  ReplayEventSource& operator=(const ReplayEventSource&) = delete;

  void start(EventSink& sink) override;
  void stop() override;
  std::string describe() const override;

  const std::vector<ReplayEvent>& events() const { return events_; }

 private:
  void run(EventSink& sink);

  std::filesystem::path file_;
  std::shared_ptr<ReplayClock> clock_;
  std::vector<ReplayEvent> events_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

}  // namespace wandrec::drivers
