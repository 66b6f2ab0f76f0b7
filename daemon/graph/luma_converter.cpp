// SPDX-License-Identifier: MIT
#include "daemon/graph/luma_converter.hpp"

#include "drivers/luma.hpp"

namespace wandrec::daemon {

void LumaConverter::stop() {
  std::lock_guard lock(mu_);
  stopped_ = true;
}

void LumaConverter::push_frame(const drivers::Frame& frame) {
  drivers::Frame luma;
  {
    std::lock_guard lock(mu_);
    if (stopped_) return;
    ++stats_.frames;
  }
  try {
    luma = drivers::to_luma(frame, pool_);
  } catch (const std::exception& e) {
    std::lock_guard lock(mu_);
    ++stats_.bad_frames;
    stats_.last_error = e.what();
    return;
  }
  next_.push_frame(luma);
}

void LumaConverter::end_of_stream(const std::string& reason) {
  next_.end_of_stream(reason);
}

ConverterStats LumaConverter::stats() const {
  std::lock_guard lock(mu_);
  return stats_;
}

}  // namespace wandrec::daemon
