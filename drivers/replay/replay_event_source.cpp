// SPDX-License-Identifier: MIT
#include "drivers/replay/replay_event_source.hpp"

#include "drivers/replay/csv_fields.hpp"

namespace wandrec::drivers {

std::vector<ReplayEvent> read_events_csv(const std::filesystem::path& path) {
  const auto rows = read_csv_rows(path);
  csv_expect_header(path, rows, {"t", "button", "action"});
  std::vector<ReplayEvent> events;
  double last = 0.0;
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const CsvRow& row = rows[r];
    ReplayEvent e;
    e.t = csv_double(path, row, row.fields[0], "t");
    if (e.t < 0.0) csv_fail(path, row.line, row.fields[0].column, "t: must be >= 0");
    if (e.t < last) {
      csv_fail(path, row.line, row.fields[0].column,
               "t: must not decrease (previous row has t = " + std::to_string(last) + ")");
    }
    last = e.t;
    const CsvField& b = row.fields[1];
    if (b.text.empty()) csv_fail(path, row.line, b.column, "button: empty");
    for (std::size_t i = 0; i < b.text.size(); ++i) {
      const char c = b.text[i];
      const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
      if (!ok) {
        csv_fail(path, row.line, b.column + i,
                 "button: \"" + b.text + "\" may only hold a-z, 0-9, '_' and '-'");
      }
    }
    e.button = b.text;
    const CsvField& a = row.fields[2];
    if (a.text == "press") {
      e.action = ButtonAction::Press;
    } else if (a.text == "release") {
      e.action = ButtonAction::Release;
    } else {
      csv_fail(path, row.line, a.column,
               "action: expected \"press\" or \"release\", got \"" + a.text + "\"");
    }
    events.push_back(std::move(e));
  }
  return events;
}

ReplayEventSource::ReplayEventSource(std::filesystem::path file, std::shared_ptr<ReplayClock> clock)
    : file_(std::move(file)), clock_(std::move(clock)), events_(read_events_csv(file_)) {
  clock_->attach_events(events_.empty() ? ReplayClock::kNever : ReplayClock::rel_ns(events_[0].t));
}

ReplayEventSource::~ReplayEventSource() {
  stop();
}

void ReplayEventSource::start(EventSink& sink) {
  stop();
  stop_ = false;
  thread_ = std::thread([this, &sink] { run(sink); });
}

void ReplayEventSource::stop() {
  stop_ = true;
  clock_->wake();
  if (thread_.joinable()) thread_.join();
}

std::string ReplayEventSource::describe() const {
  return "replay " + file_.string() + " (" + std::to_string(events_.size()) + " events)";
}

void ReplayEventSource::run(EventSink& sink) {
  for (std::size_t i = 0; i < events_.size() && !stop_; ++i) {
    const ReplayEvent& e = events_[i];
    const std::int64_t ts = clock_->to_ns(e.t);
    if (clock_->pace() == ReplayPace::Realtime) {
      ReplayClock::sleep_until(ts, stop_);
    } else {
      clock_->event_wait(ReplayClock::rel_ns(e.t), stop_);
    }
    if (stop_) break;
    sink.push_event(ButtonEvent{ts, e.button, e.action});
    clock_->event_next(i + 1 < events_.size() ? ReplayClock::rel_ns(events_[i + 1].t)
                                              : ReplayClock::kNever);
  }
  clock_->event_next(ReplayClock::kNever);
  if (!stop_) sink.end_of_stream("end of replay " + file_.string());
}

}  // namespace wandrec::drivers
