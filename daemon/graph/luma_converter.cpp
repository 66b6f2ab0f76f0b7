#include "daemon/graph/luma_converter.hpp"

#include <memory>
#include <stdexcept>

#include "daemon/gray_convert.hpp"

namespace wandrec::daemon {
namespace {
void check_gray_geometry(const drivers::Frame& f) {
  const std::size_t need = static_cast<std::size_t>(f.stride) * (f.height - 1) +
                           static_cast<std::size_t>(f.width);
  if (f.width <= 0 || f.height <= 0 || f.stride < f.width || f.data.size() < need) {
    throw std::invalid_argument("Gray8 frame " + std::to_string(f.width) + "x" +
                                std::to_string(f.height) + " stride " + std::to_string(f.stride) +
                                " does not fit its " + std::to_string(f.data.size()) + " bytes");
  }
}

// Gray8 as it came when it is Gray8 (checked), else the luma in a buffer
// the returned frame keeps alive.
drivers::Frame luma_of(const drivers::Frame& f) {
  if (f.format == drivers::PixelFormat::Gray8) {
    check_gray_geometry(f);
    return f;
  }
  auto buffer = std::make_shared<GrayBuffer>();
  to_gray(f, *buffer);
  drivers::Frame g = f;
  g.format = drivers::PixelFormat::Gray8;
  g.width = buffer->width;
  g.height = buffer->height;
  g.stride = buffer->width;
  g.data = buffer->pixels;
  g.keepalive = std::move(buffer);
  return g;
}
}  // namespace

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
    luma = luma_of(frame);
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
