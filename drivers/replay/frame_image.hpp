// SPDX-License-Identifier: MIT
#pragma once
// One image of a frame directory (PNG, JPEG, PGM, ... through OpenCV's
// imgcodecs) as a Frame in the file's own pixels: 8-bit grey as Gray8,
// 8-bit colour as Bgr24 (an alpha channel is dropped). The replay source
// pushes it as is (the daemon's converter makes it luma); `wandrec track`
// and `wandrec calibrate` pass it through drivers::to_luma (drivers/luma.hpp),
// the same conversion.
#include <filesystem>

#include "drivers/frame.hpp"

namespace wandrec::drivers {

// The pixels are owned by the frame's keepalive; timestamp and sequence are
// 0. Throws wandrec::InputError naming the file when it cannot be read or
// decoded, or its samples are not 8-bit.
Frame read_frame_image(const std::filesystem::path& file);

}  // namespace wandrec::drivers
