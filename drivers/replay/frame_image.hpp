// SPDX-License-Identifier: MIT
#pragma once
// One image of a frame directory as a Frame in the file's own pixels:
// 8-bit grey as Gray8, 8-bit colour as Bgr24. Read by content, not by the
// file's name: PNG (libpng; grey of 1 to 8 bits, colour, palette,
// interlaced; alpha and transparency are dropped), JPEG (libjpeg-turbo;
// grey or 3-component colour) and Netpbm PGM/PPM (P2, P3, P5, P6; maxval
// up to 255). Samples are kept as stored: no gamma conversion, no scaling.
// The replay source pushes the frame as is (the daemon's converter makes
// it luma); `wandrec track` and `wandrec calibrate` pass it through
// drivers::to_luma (drivers/luma.hpp), the same conversion. No OpenCV:
// the daemon links this, and imgcodecs would load GDAL and its chain.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

#include "drivers/frame.hpp"

namespace wandrec::drivers {

// The pixels are owned by the frame's keepalive; timestamp and sequence are
// 0. Throws wandrec::InputError naming the file when it cannot be read, is
// of another format, does not decode (truncated, damaged), has samples of
// more than 8 bits (16-bit PNG or PGM) or a side of 0 or over kMaxJpegSide
// (drivers/luma.hpp).
Frame read_frame_image(const std::filesystem::path& file);

// The same for the bytes of an image held in memory; errors name `name`.
// The frame owns a copy of its pixels, not `bytes`.
Frame decode_frame_image(std::span<const std::uint8_t> bytes, const std::string& name);

}  // namespace wandrec::drivers
