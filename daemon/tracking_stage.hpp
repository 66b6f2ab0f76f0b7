#pragma once
// TrackingStage: the FrameSink between a camera source and the recorder.
// push_frame (capture thread) converts the frame to grey into a one-slot
// hand-off; a detection thread runs the CubeTracker on it and reports each
// pose through `on_pose` (which the daemon posts to the recorder's
// io_context). When detection is slower than the camera the newest frame
// wins and the skipped ones are counted (live cameras). In lossless mode
// (fast replay) push_frame instead waits until its frame was tracked and
// reported, so poses and button events stay in file order.
//
// Threads: push_frame/end_of_stream on the capture thread; on_pose and
// on_end on the detection thread; stats() from anywhere. stop() joins the
// detection thread; call it after the source's stop().
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "daemon/gray_convert.hpp"
#include "drivers/frame.hpp"
#include "tracker/cube_tracker.hpp"

namespace wandrec::daemon {

struct TrackingStats {
  std::uint64_t frames = 0;
  std::uint64_t tracked = 0;  // frames with a pose
  std::uint64_t skipped = 0;  // overwritten in the slot before detection
  std::uint64_t bad_frames = 0;
  std::string last_error;
};

class TrackingStage final : public drivers::FrameSink {
 public:
  using PoseFn = std::function<void(std::int64_t ts_ns, const tracker::TrackedPose&)>;
  using EndFn = std::function<void(const std::string& reason)>;

  TrackingStage(std::unique_ptr<tracker::CubeTracker> tracker, bool lossless, PoseFn on_pose,
                EndFn on_end);
  ~TrackingStage() override;
  TrackingStage(const TrackingStage&) = delete;
  TrackingStage& operator=(const TrackingStage&) = delete;

  void push_frame(const drivers::Frame& frame) override;
  void end_of_stream(const std::string& reason) override;
  void stop();
  TrackingStats stats() const;

 private:
  void run();

  std::unique_ptr<tracker::CubeTracker> tracker_;
  const bool lossless_;
  PoseFn on_pose_;
  EndFn on_end_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  GrayBuffer slot_;
  std::int64_t slot_ts_ = 0;
  bool slot_full_ = false;
  std::uint64_t submitted_ = 0;
  std::uint64_t completed_ = 0;
  bool end_ = false;
  std::string end_reason_;
  bool stop_ = false;
  TrackingStats stats_;
  std::thread thread_;
};

}  // namespace wandrec::daemon
