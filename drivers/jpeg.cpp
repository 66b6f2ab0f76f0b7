// SPDX-License-Identifier: MIT
#include "drivers/jpeg.hpp"

// jpeglib.h needs FILE and size_t declared first.
#include <jpeglib.h>

#include <csetjmp>
#include <cstdio>

#include "drivers/luma.hpp"

namespace wandrec::drivers {
namespace {

// libjpeg reports fatal errors through error_exit, which must not return:
// jump back to the decode call. Only trivially destructible state lives
// between setjmp and longjmp (the output vector is the caller's).
struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void on_error_exit(j_common_ptr cinfo) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, err->message);
  std::longjmp(err->jump, 1);
}

void on_message(j_common_ptr cinfo, int level) {
  auto* err = reinterpret_cast<JpegError*>(cinfo->err);
  if (level < 0 && err->mgr.num_warnings++ == 0) {
    (*cinfo->err->format_message)(cinfo, err->message);
  }
}

}  // namespace

std::string decode_jpeg(std::span<const std::uint8_t> jpeg, JpegPixels want,
                        std::vector<std::uint8_t>& out, int& width, int& height, int& channels) {
  if (jpeg.size() < 4) return std::to_string(jpeg.size()) + " bytes is no JPEG";
  jpeg_decompress_struct cinfo{};
  JpegError err{};
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = on_error_exit;
  err.mgr.emit_message = on_message;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return std::string("JPEG does not decode: ") + err.message;
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, jpeg.data(), static_cast<unsigned long>(jpeg.size()));
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.image_width == 0 || cinfo.image_height == 0 ||
      cinfo.image_width > static_cast<unsigned>(kMaxJpegSide) ||
      cinfo.image_height > static_cast<unsigned>(kMaxJpegSide)) {
    std::snprintf(err.message, sizeof err.message, "JPEG size %ux%u out of range (1..%d)",
                  cinfo.image_width, cinfo.image_height, kMaxJpegSide);
    jpeg_destroy_decompress(&cinfo);
    return err.message;
  }
  if (want == JpegPixels::Gray || cinfo.jpeg_color_space == JCS_GRAYSCALE) {
    cinfo.out_color_space = JCS_GRAYSCALE;
  } else if (cinfo.num_components == 3) {
    cinfo.out_color_space = JCS_EXT_BGR;
  } else {
    std::snprintf(err.message, sizeof err.message,
                  "JPEG with %d colour components (CMYK?): grey or 3-component colour read",
                  cinfo.num_components);
    jpeg_destroy_decompress(&cinfo);
    return err.message;
  }
  jpeg_start_decompress(&cinfo);
  width = static_cast<int>(cinfo.output_width);
  height = static_cast<int>(cinfo.output_height);
  channels = cinfo.output_components;
  const std::size_t row_bytes = static_cast<std::size_t>(width) * channels;
  out.resize(row_bytes * height);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = out.data() + static_cast<std::size_t>(cinfo.output_scanline) * row_bytes;
    jpeg_read_scanlines(&cinfo, &row, 1);
    // A truncated or damaged image is refused at its first warning rather
    // than decoded to the end.
    if (err.mgr.num_warnings > 0) break;
  }
  if (err.mgr.num_warnings == 0) jpeg_finish_decompress(&cinfo);
  const bool warned = err.mgr.num_warnings > 0;
  jpeg_destroy_decompress(&cinfo);
  if (warned) return std::string("JPEG damaged: ") + err.message;
  return {};
}

}  // namespace wandrec::drivers
