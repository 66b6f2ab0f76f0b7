// SPDX-License-Identifier: MIT
// Fuzz target: the replay's image decoder (drivers/replay/frame_image.hpp:
// PNG through libpng, JPEG through libjpeg-turbo, PGM/PPM), what the
// replay back end, `wandrec track` and `wandrec calibrate` read from
// users' frame directories. Any input is a frame or an InputError naming
// the input; a frame has sides 1..kMaxJpegSide, Gray8 or Bgr24, and
// exactly stride*height bytes of pixels.
#include "drivers/replay/frame_image.hpp"

#include <cstddef>
#include <cstdint>
#include <span>

#include "common/input_error.hpp"
#include "drivers/luma.hpp"
#include "tests/fuzz/fuzz_check.hpp"

using namespace wandrec;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  drivers::Frame f;
  try {
    f = drivers::decode_frame_image(std::span<const std::uint8_t>(data, size), "fuzz.img");
  } catch (const InputError& e) {
    FUZZ_CHECK(e.file() == "fuzz.img" && !e.message().empty());
    return 0;
  }
  FUZZ_CHECK(f.width >= 1 && f.width <= drivers::kMaxJpegSide);
  FUZZ_CHECK(f.height >= 1 && f.height <= drivers::kMaxJpegSide);
  FUZZ_CHECK(f.format == drivers::PixelFormat::Gray8 || f.format == drivers::PixelFormat::Bgr24);
  const int channels = f.format == drivers::PixelFormat::Gray8 ? 1 : 3;
  FUZZ_CHECK(f.stride == f.width * channels);
  FUZZ_CHECK(f.data.size() == static_cast<std::size_t>(f.stride) * f.height);
  // Read every pixel, so a buffer shorter than it claims is a sanitizer
  // report.
  volatile std::uint8_t sink = 0;
  for (const std::uint8_t b : f.data) sink = sink ^ b;
  return 0;
}
