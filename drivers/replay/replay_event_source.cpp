// SPDX-License-Identifier: MIT
#include "drivers/replay/replay_event_source.hpp"

#include "common/csv_reader.hpp"
#include "common/number_format.hpp"

namespace wandrec::drivers {

std::vector<ReplayEvent> read_events_csv(const std::filesystem::path& path) {
  const CsvTable csv = CsvTable::read(path);
  csv.expect_header({"t", "button", "action"});
  std::vector<ReplayEvent> events;
  events.reserve(csv.rows().size());
  for (const CsvRow& row : csv.rows()) {
    ReplayEvent e;
    e.t = csv.number(row, 0);
    if (e.t < 0.0) csv.fail(row, 0, "must be >= 0");
    if (!events.empty() && e.t < events.back().t) {
      csv.fail(row, 0,
               "must not decrease (previous row has t = " + format_double(events.back().t) + ")");
    }
    const std::string& b = csv.text(row, 1);
    if (b.empty()) csv.fail(row, 1, "empty");
    for (std::size_t i = 0; i < b.size(); ++i) {
      const char c = b[i];
      const bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
      if (!ok) {
        csv.fail_at(row.line, row.fields[1].column + i,
                    "column 'button': '" + csv_echo(b) + "' may only hold a-z, 0-9, '_' and '-'");
      }
    }
    e.button = b;
    const std::string& a = csv.text(row, 2);
    if (a == "press") {
      e.action = ButtonAction::Press;
    } else if (a == "release") {
      e.action = ButtonAction::Release;
    } else {
      csv.fail(row, 2, "expected 'press' or 'release', got '" + csv_echo(a) + "'");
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
