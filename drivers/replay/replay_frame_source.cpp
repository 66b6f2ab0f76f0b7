// SPDX-License-Identifier: MIT
#include "drivers/replay/replay_frame_source.hpp"

#include "common/input_error.hpp"
#include "drivers/replay/frame_image.hpp"
#include "drivers/replay/frame_list.hpp"

namespace wandrec::drivers {

ReplayFrameSource::ReplayFrameSource(ReplayFrameOptions options, std::shared_ptr<ReplayClock> clock)
    : options_(std::move(options)), clock_(std::move(clock)) {
  entries_ = read_frame_list(options_.dir);
  clock_->attach_frames();
}

ReplayFrameSource::~ReplayFrameSource() {
  stop();
}

void ReplayFrameSource::start(FrameSink& sink) {
  stop();
  stop_ = false;
  thread_ = std::thread([this, &sink] { run(sink); });
}

void ReplayFrameSource::stop() {
  stop_ = true;
  clock_->wake();
  if (thread_.joinable()) thread_.join();
}

SourceStats ReplayFrameSource::stats() const {
  SourceStats s;
  s.frames = frames_.load();
  s.errors = errors_.load();
  return s;
}

std::string ReplayFrameSource::describe() const {
  return "replay " + options_.dir.string() + " (" + std::to_string(entries_.size()) + " frames, " +
         (clock_->pace() == ReplayPace::Fast ? "fast" : "real time") + ")";
}

std::string ReplayFrameSource::last_error() const {
  std::lock_guard lock(error_mu_);
  return last_error_;
}

void ReplayFrameSource::run(FrameSink& sink) {
  std::uint64_t sequence = 0;
  for (const FrameEntry& e : entries_) {
    if (stop_) break;
    const std::int64_t ts = clock_->to_ns(e.t);
    if (clock_->pace() == ReplayPace::Realtime) {
      ReplayClock::sleep_until(ts, stop_);
      if (stop_) break;
    }
    Frame f;
    try {
      f = read_frame_image(e.file);
    } catch (const InputError& err) {
      ++errors_;
      std::lock_guard lock(error_mu_);
      last_error_ = err.what();
      ++sequence;
      continue;
    }
    clock_->frame_before(ReplayClock::rel_ns(e.t), stop_);
    if (stop_) break;
    f.timestamp_ns = ts;
    f.sequence = sequence++;
    sink.push_frame(f);
    ++frames_;
  }
  clock_->frames_done();
  if (!stop_) sink.end_of_stream("end of replay " + options_.dir.string());
}

}  // namespace wandrec::drivers
