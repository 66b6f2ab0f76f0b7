// SPDX-License-Identifier: MIT
#pragma once
// JPEG decoding with libjpeg(-turbo), shared by the MJPEG luma conversion
// (luma.hpp) and the replay's image reader (replay/frame_image.hpp).
// libjpeg warnings count as errors: a damaged image is refused, not
// half-decoded. Tables a UVC camera leaves out are the standard ones.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace wandrec::drivers {

enum class JpegPixels {
  Gray,    // always one channel: the Y component (colour files too)
  Native,  // grey files as one channel, colour ones as B,G,R (three)
};

// Decodes `jpeg` into `out` (resized to width*height*channels, rows
// without padding). Returns an empty string, or what is wrong with the
// image: it does not decode, is damaged, is CMYK (with Native), or claims
// a side of 0 or over kMaxJpegSide (luma.hpp).
std::string decode_jpeg(std::span<const std::uint8_t> jpeg, JpegPixels want,
                        std::vector<std::uint8_t>& out, int& width, int& height, int& channels);

}  // namespace wandrec::drivers
