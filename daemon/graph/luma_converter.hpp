// SPDX-License-Identifier: MIT
#pragma once
// LumaConverter: the graph's first stage after the camera. Each frame is
// passed on as Gray8 through drivers::to_luma (drivers/luma.hpp): a Gray8
// frame unchanged (same pixels, same keepalive), any other format converted
// into a buffer of the converter's pool that the new frame's keepalive
// returns. A frame that cannot be converted (geometry that does not fit its
// data, an undecodable JPEG) is counted with its error and dropped.
//
// Threads: push_frame/end_of_stream on the capture thread (the conversion
// runs there); stats() from anywhere.
#include <cstdint>
#include <mutex>
#include <string>

#include "daemon/graph/node.hpp"
#include "drivers/buffer_pool.hpp"
#include "drivers/frame.hpp"

namespace wandrec::daemon {

struct ConverterStats {
  std::uint64_t frames = 0;      // received
  std::uint64_t bad_frames = 0;  // dropped as unconvertible
  std::string last_error;
};

class LumaConverter final : public Node, public drivers::FrameSink {
 public:
  explicit LumaConverter(drivers::FrameSink& next) : next_(next) {}

  std::string_view name() const override { return "luma converter"; }
  void stop() override;
  void push_frame(const drivers::Frame& frame) override;
  void end_of_stream(const std::string& reason) override;
  ConverterStats stats() const;

 private:
  drivers::FrameSink& next_;
  drivers::BufferPool pool_;
  mutable std::mutex mu_;
  ConverterStats stats_;
  bool stopped_ = false;
};

}  // namespace wandrec::daemon
