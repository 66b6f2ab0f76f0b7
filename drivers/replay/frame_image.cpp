// SPDX-License-Identifier: MIT
#include "drivers/replay/frame_image.hpp"

#include <png.h>

#include <cctype>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "common/input_error.hpp"
#include "drivers/jpeg.hpp"
#include "drivers/luma.hpp"

namespace wandrec::drivers {
namespace {

// Pixels of a decoded file: rows of width*channels bytes, no padding.
struct Pixels {
  std::vector<std::uint8_t> bytes;
  int width = 0;
  int height = 0;
  int channels = 0;
};

std::string size_problem(long width, long height) {
  return "size " + std::to_string(width) + "x" + std::to_string(height) + " out of range (1.." +
         std::to_string(kMaxJpegSide) + ")";
}

// ---- PNG (libpng) ----------------------------------------------------------

// libpng reports errors through a callback that must not return: it
// records the message and jumps back to the decode call. Only trivially
// destructible state lives between setjmp and longjmp (the output vector
// is the caller's).
struct PngInput {
  const std::uint8_t* data;
  std::size_t size;
  std::size_t pos;
  char message[256];
};

void png_on_error(png_structp png, png_const_charp message) {
  auto* in = static_cast<PngInput*>(png_get_error_ptr(png));
  std::snprintf(in->message, sizeof in->message, "PNG does not decode: %s", message);
  png_longjmp(png, 1);
}

// Warnings (an odd colour profile, a damaged ancillary chunk) leave the
// pixels intact; libpng has already chosen to go on.
void png_on_warning(png_structp, png_const_charp) {}

void png_read_bytes(png_structp png, png_bytep out, png_size_t n) {
  auto* in = static_cast<PngInput*>(png_get_io_ptr(png));
  if (n > in->size - in->pos) png_error(png, "the file ends inside the image");
  std::memcpy(out, in->data + in->pos, n);
  in->pos += n;
}

// Grey (of any bit depth up to 8) as one channel, colour and palette as
// B,G,R; alpha and transparency are dropped, samples kept as stored (no
// gamma conversion). Returns false with in.message set.
bool decode_png(PngInput& in, Pixels& out) {
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, &in, png_on_error, png_on_warning);
  if (png == nullptr) {
    std::snprintf(in.message, sizeof in.message, "PNG decoder could not start");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    std::snprintf(in.message, sizeof in.message, "PNG decoder could not start");
    png_destroy_read_struct(&png, nullptr, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_set_read_fn(png, &in, png_read_bytes);
  png_set_user_limits(png, kMaxJpegSide, kMaxJpegSide);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info);
  const png_uint_32 height = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info);
  const int colour_type = png_get_color_type(png, info);
  if (depth > 8) {
    std::snprintf(in.message, sizeof in.message, "%d-bit samples (8-bit images read)", depth);
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  // zlib expands at most about 1032:1, so a header claiming more rows
  // than the rest of the file can hold is refused before the pixels are
  // allocated.
  const std::size_t stored = (png_get_rowbytes(png, info) + 1) * height;
  if (stored / 1032 > in.size - in.pos + 1024)
    png_error(png, "the file is too short for the size in its header");
  const bool colour = (colour_type & PNG_COLOR_MASK_COLOR) != 0;
  if (colour_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (!colour && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  png_set_strip_alpha(png);
  if (colour) png_set_bgr(png);
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  out.width = static_cast<int>(width);
  out.height = static_cast<int>(height);
  out.channels = colour ? 3 : 1;
  const std::size_t row_bytes = static_cast<std::size_t>(out.width) * out.channels;
  if (png_get_rowbytes(png, info) != row_bytes) png_error(png, "unexpected row layout");
  out.bytes.resize(row_bytes * out.height);
  for (int pass = 0; pass < passes; ++pass) {
    for (int y = 0; y < out.height; ++y) {
      png_read_row(png, out.bytes.data() + row_bytes * y, nullptr);
    }
  }
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

// ---- PGM / PPM (Netpbm P2, P3, P5, P6) ------------------------------------

class NetpbmReader {
 public:
  explicit NetpbmReader(std::span<const std::uint8_t> bytes) : b_(bytes) {}

  // The next whitespace-separated decimal number, skipping # comments.
  // Returns -1 when there is none.
  long number() {
    for (;;) {
      while (pos_ < b_.size() && std::isspace(b_[pos_])) ++pos_;
      if (pos_ < b_.size() && b_[pos_] == '#') {
        while (pos_ < b_.size() && b_[pos_] != '\n') ++pos_;
        continue;
      }
      break;
    }
    long v = 0;
    const std::size_t start = pos_;
    while (pos_ < b_.size() && std::isdigit(b_[pos_]) && v <= 1000000) {
      v = v * 10 + (b_[pos_++] - '0');
    }
    return pos_ == start || v > 1000000 ? -1 : v;
  }
  // After the header's last number: exactly one whitespace byte, then the
  // binary samples.
  bool skip_one_space() {
    if (pos_ >= b_.size() || !std::isspace(b_[pos_])) return false;
    ++pos_;
    return true;
  }
  std::size_t pos() const { return pos_; }
  void seek(std::size_t p) { pos_ = p; }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
};

// Samples as stored (not scaled to 255). Returns an empty string or the
// problem.
std::string decode_netpbm(std::span<const std::uint8_t> bytes, Pixels& out) {
  const char kind = static_cast<char>(bytes[1]);
  const bool binary = kind == '5' || kind == '6';
  out.channels = kind == '3' || kind == '6' ? 3 : 1;
  NetpbmReader r(bytes);
  r.seek(2);
  const long width = r.number();
  const long height = r.number();
  const long maxval = r.number();
  if (width < 0 || height < 0 || maxval < 0) return "PGM/PPM header is not width height maxval";
  if (width == 0 || height == 0 || width > kMaxJpegSide || height > kMaxJpegSide) {
    return size_problem(width, height);
  }
  if (maxval == 0 || maxval > 65535) {
    return "PGM/PPM maxval " + std::to_string(maxval) + " out of range (1..65535)";
  }
  if (maxval > 255) return "16-bit samples (maxval " + std::to_string(maxval) + "; 8-bit read)";
  out.width = static_cast<int>(width);
  out.height = static_cast<int>(height);
  const std::size_t n = static_cast<std::size_t>(width) * height * out.channels;
  if (binary) {
    if (!r.skip_one_space()) return "PGM/PPM header does not end in a whitespace byte";
    if (bytes.size() - r.pos() < n) {
      return "the file ends inside the image (" + std::to_string(bytes.size() - r.pos()) + " of " +
             std::to_string(n) + " sample bytes)";
    }
    out.bytes.assign(bytes.begin() + static_cast<std::ptrdiff_t>(r.pos()),
                     bytes.begin() + static_cast<std::ptrdiff_t>(r.pos() + n));
  } else {
    // Each sample takes a digit and a separator: a header claiming more
    // than the file can hold is refused before the samples are allocated.
    if ((bytes.size() - r.pos() + 1) / 2 < n) {
      return "the file ends inside the image (" + std::to_string(bytes.size() - r.pos()) +
             " bytes for " + std::to_string(n) + " samples)";
    }
    out.bytes.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const long v = r.number();
      if (v < 0 || v > maxval) {
        return "sample " + std::to_string(i + 1) + " of " + std::to_string(n) +
               (v < 0 ? " missing or not a number" : " over maxval");
      }
      out.bytes[i] = static_cast<std::uint8_t>(v);
    }
  }
  if (kind == '3' || kind == '6') {
    // Netpbm stores R,G,B; frames of colour files are B,G,R.
    for (std::size_t i = 0; i + 2 < n; i += 3) std::swap(out.bytes[i], out.bytes[i + 2]);
  }
  return {};
}

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) throw InputError(file.string(), "is a directory");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string(), std::string("cannot open: ") + std::strerror(errno));
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(file.string(), "read error");
  return bytes;
}

bool starts_with(std::span<const std::uint8_t> b, const char* magic, std::size_t n) {
  return b.size() >= n && std::memcmp(b.data(), magic, n) == 0;
}

}  // namespace

Frame read_frame_image(const std::filesystem::path& file) {
  return decode_frame_image(read_bytes(file), file.string());
}

Frame decode_frame_image(std::span<const std::uint8_t> bytes, const std::string& name) {
  auto pixels = std::make_shared<Pixels>();
  std::string problem;
  if (starts_with(bytes, "\x89PNG\r\n\x1a\n", 8)) {
    PngInput in{bytes.data(), bytes.size(), 0, {}};
    if (!decode_png(in, *pixels)) problem = in.message;
  } else if (starts_with(bytes, "\xff\xd8\xff", 3)) {
    problem = decode_jpeg(bytes, JpegPixels::Native, pixels->bytes, pixels->width, pixels->height,
                          pixels->channels);
  } else if (bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] != 0 &&
             std::strchr("2356", bytes[1]) != nullptr) {
    problem = decode_netpbm(bytes, *pixels);
  } else {
    problem = bytes.empty()
                  ? "empty file"
                  : "not a PNG, JPEG or PGM/PPM (P2, P3, P5, P6) image, by its first bytes";
  }
  if (!problem.empty()) throw InputError(name, problem);
  Frame f;
  f.width = pixels->width;
  f.height = pixels->height;
  f.stride = pixels->width * pixels->channels;
  f.format = pixels->channels == 1 ? PixelFormat::Gray8 : PixelFormat::Bgr24;
  f.data = std::span<const std::uint8_t>(pixels->bytes);
  f.keepalive = std::move(pixels);
  return f;
}

}  // namespace wandrec::drivers
