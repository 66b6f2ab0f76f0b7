// SPDX-License-Identifier: MIT
#include "daemon/take_machine.hpp"

namespace wandrec::daemon {

using drivers::ButtonAction;

std::vector<TakeAction> TakeMachine::finish(TakeAction::Kind kind, std::int64_t ts) {
  std::vector<TakeAction> out;
  if (section_open_) {
    out.push_back({TakeAction::MarkClose, ts});
    section_open_ = false;
  }
  out.push_back({kind, ts});
  open_ = false;
  stop_pending_ = false;
  return out;
}

std::vector<TakeAction> TakeMachine::on_event(const drivers::ButtonEvent& e) {
  std::vector<TakeAction> out = on_time(e.timestamp_ns);
  auto append = [&out](std::vector<TakeAction> more) {
    out.insert(out.end(), more.begin(), more.end());
  };
  if (e.button == map_.record) {
    if (e.action == ButtonAction::Press) {
      if (!open_) {
        open_ = true;
        start_ns_ = e.timestamp_ns;
        stop_pending_ = false;
        section_open_ = false;
        out.push_back({TakeAction::StartTake, e.timestamp_ns});
      } else if (!stop_pending_) {
        if (map_.long_press_ns <= 0) {
          append(finish(TakeAction::StopTake, e.timestamp_ns));
        } else {
          stop_pending_ = true;
          stop_press_ns_ = e.timestamp_ns;
        }
      }
    } else if (open_ && stop_pending_) {
      const bool long_press = e.timestamp_ns - stop_press_ns_ >= map_.long_press_ns;
      append(finish(long_press ? TakeAction::CancelTake : TakeAction::StopTake, stop_press_ns_));
    }
  } else if (e.button == map_.cancel) {
    if (e.action == ButtonAction::Press && open_) {
      append(finish(TakeAction::CancelTake, e.timestamp_ns));
    }
  } else if (e.button == map_.mark) {
    if (e.action == ButtonAction::Press && open_ && !stop_pending_) {
      section_open_ = !section_open_;
      out.push_back({section_open_ ? TakeAction::MarkOpen : TakeAction::MarkClose, e.timestamp_ns});
    }
  }
  return out;
}

std::vector<TakeAction> TakeMachine::on_time(std::int64_t now_ns) {
  if (open_ && stop_pending_ && now_ns - stop_press_ns_ >= map_.long_press_ns) {
    return finish(TakeAction::CancelTake, stop_press_ns_);
  }
  return {};
}

std::vector<TakeAction> TakeMachine::force_stop(std::int64_t ts_ns) {
  if (!open_) return {};
  return finish(TakeAction::StopTake, stop_pending_ ? stop_press_ns_ : ts_ns);
}

std::vector<TakeAction> TakeMachine::force_start(std::int64_t ts_ns) {
  if (open_) return {};
  open_ = true;
  start_ns_ = ts_ns;
  stop_pending_ = false;
  section_open_ = false;
  return {{TakeAction::StartTake, ts_ns}};
}

bool TakeMachine::accepts(std::int64_t ts_ns) const {
  if (!open_ || ts_ns < start_ns_) return false;
  return !stop_pending_ || ts_ns < stop_press_ns_;
}

const char* to_string(RecorderState s) {
  switch (s) {
    case RecorderState::Idle: return "idle";
    case RecorderState::Recording: return "recording";
    case RecorderState::Processing: return "processing";
    case RecorderState::Uploading: return "uploading";
  }
  return "unknown";
}

RecorderState recorder_state(bool take_open, std::size_t processing, std::size_t uploading) {
  if (take_open) return RecorderState::Recording;
  if (processing > 0) return RecorderState::Processing;
  if (uploading > 0) return RecorderState::Uploading;
  return RecorderState::Idle;
}

}  // namespace wandrec::daemon
