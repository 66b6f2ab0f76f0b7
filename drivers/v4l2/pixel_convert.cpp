#include "drivers/v4l2/pixel_convert.hpp"

#include <jpeglib.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>

namespace wandrec::drivers {

void yuyv_to_gray(std::span<const std::uint8_t> src, int width, int height, int src_stride,
                  std::uint8_t* dst, int dst_stride) {
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* s = src.data() + static_cast<std::size_t>(y) * src_stride;
    std::uint8_t* d = dst + static_cast<std::size_t>(y) * dst_stride;
    for (int x = 0; x < width; ++x) d[x] = s[2 * x];
  }
}

namespace {

// libjpeg reports fatal errors through error_exit, which must not return:
// jump back to the decode call. Only trivially destructible state lives
// between setjmp and longjmp.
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

bool mjpeg_to_gray(std::span<const std::uint8_t> jpeg, DecodedGray& out, std::string& error) {
  if (jpeg.size() < 4) {
    error = "JPEG of " + std::to_string(jpeg.size()) + " bytes";
    return false;
  }
  jpeg_decompress_struct cinfo{};
  JpegError err{};
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = on_error_exit;
  err.mgr.emit_message = on_message;
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    error = std::string("JPEG: ") + err.message;
    return false;
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, jpeg.data(), static_cast<unsigned long>(jpeg.size()));
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.image_width == 0 || cinfo.image_height == 0 ||
      cinfo.image_width > static_cast<unsigned>(kMaxJpegSide) ||
      cinfo.image_height > static_cast<unsigned>(kMaxJpegSide)) {
    std::snprintf(err.message, sizeof err.message, "size %ux%u out of range", cinfo.image_width,
                  cinfo.image_height);
    jpeg_destroy_decompress(&cinfo);
    error = std::string("JPEG: ") + err.message;
    return false;
  }
  cinfo.out_color_space = JCS_GRAYSCALE;
  jpeg_start_decompress(&cinfo);
  out.width = static_cast<int>(cinfo.output_width);
  out.height = static_cast<int>(cinfo.output_height);
  out.pixels.resize(static_cast<std::size_t>(out.width) * out.height);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = out.pixels.data() + static_cast<std::size_t>(cinfo.output_scanline) * out.width;
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  const bool warned = err.mgr.num_warnings > 0;
  jpeg_destroy_decompress(&cinfo);
  if (warned) {
    error = std::string("JPEG damaged: ") + err.message;
    return false;
  }
  return true;
}

}  // namespace wandrec::drivers
