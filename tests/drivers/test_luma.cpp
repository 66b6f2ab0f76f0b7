// SPDX-License-Identifier: MIT
// Luma conversion of every capture format (drivers/luma.hpp), with the
// JPEGs made here with libjpeg, and the buffer pool behind converted frames.
#include <gtest/gtest.h>
#include <jpeglib.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/buffer_pool.hpp"
#include "drivers/luma.hpp"

using namespace wandrec::drivers;

namespace {

// An RGB test image: smooth gradients, so JPEG at high quality stays close.
std::vector<std::uint8_t> gradient_rgb(int w, int h) {
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      auto* p = &rgb[(static_cast<std::size_t>(y) * w + x) * 3];
      p[0] = static_cast<std::uint8_t>(x * 255 / (w - 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / (h - 1));
      p[2] = static_cast<std::uint8_t>(128);
    }
  }
  return rgb;
}

std::vector<std::uint8_t> encode_jpeg(const std::vector<std::uint8_t>& rgb, int w, int h,
                                      int quality) {
  jpeg_compress_struct c{};
  jpeg_error_mgr err{};
  c.err = jpeg_std_error(&err);
  jpeg_create_compress(&c);
  unsigned char* mem = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&c, &mem, &size);
  c.image_width = static_cast<JDIMENSION>(w);
  c.image_height = static_cast<JDIMENSION>(h);
  c.input_components = 3;
  c.in_color_space = JCS_RGB;
  jpeg_set_defaults(&c);
  jpeg_set_quality(&c, quality, TRUE);
  jpeg_start_compress(&c, TRUE);
  while (c.next_scanline < c.image_height) {
    JSAMPROW row =
        const_cast<std::uint8_t*>(&rgb[static_cast<std::size_t>(c.next_scanline) * w * 3]);
    jpeg_write_scanlines(&c, &row, 1);
  }
  jpeg_finish_compress(&c);
  std::vector<std::uint8_t> out(mem, mem + size);
  jpeg_destroy_compress(&c);
  std::free(mem);
  return out;
}

// Removes every DHT (FFC4) segment, as UVC cameras' MJPEG frames do.
std::vector<std::uint8_t> strip_huffman_tables(const std::vector<std::uint8_t>& j) {
  std::vector<std::uint8_t> out(j.begin(), j.begin() + 2);  // SOI
  std::size_t i = 2;
  while (i + 4 <= j.size() && j[i] == 0xFF && j[i + 1] != 0xDA) {
    const std::size_t len = (static_cast<std::size_t>(j[i + 2]) << 8) | j[i + 3];
    if (j[i + 1] != 0xC4) out.insert(out.end(), j.begin() + i, j.begin() + i + 2 + len);
    i += 2 + len;
  }
  out.insert(out.end(), j.begin() + i, j.end());  // SOS and entropy-coded data
  return out;
}

double luma_of(const std::uint8_t* p) {
  return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

// A frame over `bytes` with the given geometry; `owner` stands for the
// buffer's owner (an mmap slot, a request).
Frame frame_over(const std::vector<std::uint8_t>& bytes, PixelFormat format, int w, int h,
                 int stride, std::shared_ptr<const void> owner = nullptr) {
  Frame f;
  f.width = w;
  f.height = h;
  f.stride = stride;
  f.format = format;
  f.data = bytes;
  f.timestamp_ns = 123'456'789;
  f.sequence = 42;
  f.keepalive = std::move(owner);
  return f;
}

std::string error_of(const Frame& f, BufferPool& pool) {
  try {
    to_luma(f, pool);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Luma, Gray8IsReturnedAsIsWithoutACopy) {
  const int w = 5, h = 3, stride = 8;
  std::vector<std::uint8_t> bytes(stride * h);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i);
  auto owner = std::make_shared<int>(7);
  BufferPool pool;
  const Frame g = to_luma(frame_over(bytes, PixelFormat::Gray8, w, h, stride, owner), pool);
  EXPECT_EQ(g.format, PixelFormat::Gray8);
  EXPECT_EQ(g.data.data(), bytes.data());
  EXPECT_EQ(g.data.size(), bytes.size());
  EXPECT_EQ(g.stride, stride);
  EXPECT_EQ(g.keepalive.get(), owner.get());
  EXPECT_EQ(owner.use_count(), 2);  // ours and the frame's
  EXPECT_EQ(g.timestamp_ns, 123'456'789);
  EXPECT_EQ(g.sequence, 42u);
  EXPECT_EQ(pool.allocated(), 0u);
}

TEST(Luma, Nv12IsAViewOfItsLumaPlane) {
  const int w = 6, h = 4, stride = 8;
  std::vector<std::uint8_t> bytes(stride * h * 3 / 2);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < stride; ++x) bytes[y * stride + x] = static_cast<std::uint8_t>(10 * y + x);
  }
  std::fill(bytes.begin() + stride * h, bytes.end(), 0x80);  // interleaved UV plane
  auto owner = std::make_shared<int>(0);
  BufferPool pool;
  const Frame g = to_luma(frame_over(bytes, PixelFormat::Nv12, w, h, stride, owner), pool);
  EXPECT_EQ(g.format, PixelFormat::Gray8);
  EXPECT_EQ(g.data.data(), bytes.data());
  ASSERT_EQ(g.data.size(), static_cast<std::size_t>(stride * h));  // the UV plane is cut off
  EXPECT_EQ(g.width, w);
  EXPECT_EQ(g.height, h);
  EXPECT_EQ(g.stride, stride);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) EXPECT_EQ(g.data[y * stride + x], 10 * y + x);
  }
  EXPECT_EQ(g.keepalive.get(), owner.get());
  EXPECT_EQ(g.sequence, 42u);
  EXPECT_EQ(pool.allocated(), 0u);
}

TEST(Luma, YuyvLumaIsEveryOtherByteWithStrides) {
  const int w = 6, h = 3, stride = 16;  // padded rows
  std::vector<std::uint8_t> bytes(stride * h, 0xEE);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      bytes[y * stride + 2 * x] = static_cast<std::uint8_t>(10 * y + x);   // Y
      bytes[y * stride + 2 * x + 1] = static_cast<std::uint8_t>(200 + x);  // U/V
    }
  }
  BufferPool pool;
  const Frame g = to_luma(frame_over(bytes, PixelFormat::Yuyv, w, h, stride), pool);
  EXPECT_EQ(g.format, PixelFormat::Gray8);
  EXPECT_EQ(g.stride, w);
  ASSERT_EQ(g.data.size(), static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) EXPECT_EQ(g.data[y * w + x], 10 * y + x);
  }
  EXPECT_EQ(g.timestamp_ns, 123'456'789);
  EXPECT_EQ(g.sequence, 42u);
  EXPECT_EQ(pool.allocated(), 1u);
}

TEST(Luma, Rgb24AndBgr24AreWeightedBt601InFixedPoint) {
  // Four pixels a row, rows padded to 14 bytes; expected (77R+150G+29B+128)>>8.
  const int w = 4, h = 2, stride = 14;
  const std::uint8_t px[2][4][3] = {{{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}},
                                    {{10, 20, 30}, {0, 0, 0}, {128, 64, 32}, {1, 2, 3}}};
  const int want[2][4] = {{77, 149, 29, 255}, {18, 0, 80, 2}};
  std::vector<std::uint8_t> rgb(stride * h, 0xAB), bgr(stride * h, 0xAB);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < 3; ++c) {
        rgb[y * stride + 3 * x + c] = px[y][x][c];
        bgr[y * stride + 3 * x + c] = px[y][x][2 - c];
      }
    }
  }
  BufferPool pool;
  const Frame a = to_luma(frame_over(rgb, PixelFormat::Rgb24, w, h, stride), pool);
  const Frame b = to_luma(frame_over(bgr, PixelFormat::Bgr24, w, h, stride), pool);
  ASSERT_EQ(a.data.size(), static_cast<std::size_t>(w * h));
  ASSERT_EQ(b.data.size(), static_cast<std::size_t>(w * h));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      EXPECT_EQ(a.data[y * w + x], want[y][x]) << x << "," << y;
      EXPECT_EQ(b.data[y * w + x], want[y][x]) << x << "," << y;
    }
  }
  EXPECT_EQ(a.stride, w);
  EXPECT_EQ(a.format, PixelFormat::Gray8);
}

TEST(Luma, MjpegDecodesToLumaOfTheImage) {
  const int w = 64, h = 48;
  const auto rgb = gradient_rgb(w, h);
  const auto jpeg = encode_jpeg(rgb, w, h, 95);
  BufferPool pool;
  // Width and height come from the JPEG, not from the frame.
  const Frame g = to_luma(frame_over(jpeg, PixelFormat::Mjpeg, 0, 0, 0), pool);
  ASSERT_EQ(g.width, w);
  ASSERT_EQ(g.height, h);
  EXPECT_EQ(g.stride, w);
  ASSERT_EQ(g.data.size(), static_cast<std::size_t>(w * h));
  double max_err = 0;
  for (int i = 0; i < w * h; ++i) {
    max_err = std::max(max_err, std::abs(g.data[i] - luma_of(&rgb[i * 3])));
  }
  EXPECT_LT(max_err, 4.0);  // JPEG q95 on a smooth gradient: a few grey levels
  EXPECT_EQ(g.sequence, 42u);
}

TEST(Luma, MjpegWithoutHuffmanTablesUsesStandardOnes) {
  const int w = 32, h = 32;
  const auto jpeg = encode_jpeg(gradient_rgb(w, h), w, h, 90);  // standard tables
  const auto uvc = strip_huffman_tables(jpeg);
  ASSERT_LT(uvc.size(), jpeg.size());
  BufferPool pool;
  const Frame a = to_luma(frame_over(jpeg, PixelFormat::Mjpeg, w, h, w), pool);
  const Frame b = to_luma(frame_over(uvc, PixelFormat::Mjpeg, w, h, w), pool);
  ASSERT_EQ(a.data.size(), b.data.size());
  EXPECT_TRUE(std::equal(a.data.begin(), a.data.end(), b.data.begin()));
}

TEST(Luma, DamagedJpegIsRejectedWithAReason) {
  const int w = 32, h = 32;
  const auto jpeg = encode_jpeg(gradient_rgb(w, h), w, h, 90);
  BufferPool pool;
  const std::vector<std::uint8_t> truncated(jpeg.begin(), jpeg.begin() + jpeg.size() / 2);
  const std::string cut = error_of(frame_over(truncated, PixelFormat::Mjpeg, w, h, w), pool);
  // Depending on where the cut falls: a damaged scan or a broken table.
  EXPECT_EQ(cut.rfind("MJPG frame: JPEG ", 0), 0u) << cut;
  const std::vector<std::uint8_t> garbage(500, 0x42);
  const std::string junk = error_of(frame_over(garbage, PixelFormat::Mjpeg, w, h, w), pool);
  EXPECT_EQ(junk.rfind("MJPG frame: JPEG does not decode: ", 0), 0u) << junk;
  const std::vector<std::uint8_t> tiny{0xFF, 0xD8};
  EXPECT_EQ(error_of(frame_over(tiny, PixelFormat::Mjpeg, w, h, w), pool),
            "MJPG frame: 2 bytes is no JPEG");
}

TEST(Luma, SizesThatDoNotFitTheDataAreNamed) {
  BufferPool pool;
  const std::vector<std::uint8_t> bytes(100);
  EXPECT_EQ(error_of(frame_over(bytes, PixelFormat::Yuyv, 10, 5, 20), pool), "no error")
      << "exactly enough: the last row needs no padding";
  EXPECT_EQ(error_of(frame_over(bytes, PixelFormat::Yuyv, 10, 6, 20), pool),
            "YUYV frame: holds 100 bytes, 10x6 stride 20 needs 120");
  EXPECT_EQ(error_of(frame_over(bytes, PixelFormat::Rgb24, 10, 2, 20), pool),
            "RGB3 frame: size 10x2 stride 20 is not valid");
  EXPECT_EQ(error_of(frame_over(bytes, PixelFormat::Gray8, 0, 2, 20), pool),
            "GREY frame: size 0x2 stride 20 is not valid");
  EXPECT_EQ(error_of(frame_over(bytes, PixelFormat::Nv12, 10, 11, 10), pool),
            "NV12 frame: holds 100 bytes, 10x11 stride 10 needs 110");
}

TEST(BufferPool, ConvertedFramesReturnTheirBufferToThePool) {
  const int w = 4, h = 2;
  const std::vector<std::uint8_t> yuyv(2 * w * h, 9);
  BufferPool pool(2);
  const Frame src = frame_over(yuyv, PixelFormat::Yuyv, w, h, 2 * w);
  const std::uint8_t* first = nullptr;
  {
    const Frame a = to_luma(src, pool);
    first = a.data.data();
    EXPECT_EQ(pool.idle(), 0u);
  }
  EXPECT_EQ(pool.idle(), 1u);  // back once its last holder let go
  {
    const Frame a = to_luma(src, pool);
    EXPECT_EQ(a.data.data(), first);  // reused, not reallocated
    const Frame b = to_luma(src, pool);
    const Frame c = to_luma(src, pool);
    EXPECT_NE(b.data.data(), first);
    EXPECT_NE(c.data.data(), b.data.data());
    EXPECT_EQ(pool.allocated(), 3u);  // three frames held at once
    EXPECT_EQ(b.data[0], 9);
  }
  EXPECT_EQ(pool.idle(), 2u);  // max_idle: the third is freed
}

TEST(BufferPool, BufferOutlivesThePool) {
  std::shared_ptr<std::vector<std::uint8_t>> held;
  {
    BufferPool pool;
    held = pool.take(16);
    EXPECT_EQ(held->size(), 16u);
  }
  (*held)[15] = 1;  // still valid; freed with its last holder
  held.reset();
}
