// SPDX-License-Identifier: MIT
// drivers::read_frame_image: every image kind a frame directory may hold,
// written here by other encoders (libpng's writer, OpenCV's imgcodecs, by
// hand for Netpbm), read back in the file's own pixels; and the files it
// must refuse, each an InputError naming the file.
#include <gtest/gtest.h>
#include <png.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <utility>
#include <vector>

#include "common/input_error.hpp"
#include "drivers/buffer_pool.hpp"
#include "drivers/luma.hpp"
#include "drivers/replay/frame_image.hpp"

namespace fs = std::filesystem;
using wandrec::InputError;
using namespace wandrec::drivers;

namespace {

class FrameImage : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(WANDREC_BINARY_DIR) / "test-tmp" /
           ("frame-image-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

void spit(const fs::path& p, const std::string& s) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << s;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Writes a PNG with libpng: `rows` are the packed samples of each row as
// the PNG stores them (for depth < 8, several pixels a byte).
struct PngSpec {
  PngSpec(int w, int h, int d, int type, bool adam7 = false)
      : width(w), height(h), depth(d), colour_type(type), interlaced(adam7) {}
  int width, height, depth, colour_type;
  bool interlaced;
  std::vector<png_color> palette;
  std::vector<png_byte> trans;  // palette alpha (tRNS)
};

void write_png_file(const fs::path& file, const PngSpec& s,
                    std::vector<std::vector<png_byte>> rows) {
  FILE* fp = std::fopen(file.c_str(), "wb");
  ASSERT_NE(fp, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, fp);
  png_set_IHDR(png, info, s.width, s.height, s.depth, s.colour_type,
               s.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!s.palette.empty()) {
    png_set_PLTE(png, info, s.palette.data(), static_cast<int>(s.palette.size()));
  }
  if (!s.trans.empty()) {
    png_set_tRNS(png, info, s.trans.data(), static_cast<int>(s.trans.size()), nullptr);
  }
  png_write_info(png, info);
  std::vector<png_bytep> ptrs;
  ptrs.reserve(rows.size());
  for (auto& r : rows) ptrs.push_back(r.data());
  png_write_image(png, ptrs.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(fp);
}

// Sample of a frame: channel c of pixel (x, y).
int at(const Frame& f, int x, int y, int c = 0) {
  const int channels = f.format == PixelFormat::Gray8 ? 1 : 3;
  return f
      .data[static_cast<std::size_t>(y) * f.stride + static_cast<std::size_t>(x) * channels + c];
}

void expect_input_error(const fs::path& file, const std::string& part) {
  try {
    read_frame_image(file);
    ADD_FAILURE() << file << " read";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), file.string()) << e.what();
    EXPECT_EQ(e.line(), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

// A frame image in its own pixels: grey as Gray8, colour as Bgr24 with the
// file's bytes, which to_luma weighs as (77R + 150G + 29B + 128) >> 8.
TEST_F(FrameImage, GreyAndColourPngKeepTheirPixels) {
  cv::Mat colour(2, 3, CV_8UC3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) colour.at<cv::Vec3b>(y, x) = cv::Vec3b(40 * x, 100 + y, 200 - x);
  ASSERT_TRUE(cv::imwrite((dir_ / "colour.png").string(), colour));
  ASSERT_TRUE(cv::imwrite((dir_ / "grey.png").string(), cv::Mat(2, 3, CV_8UC1, cv::Scalar(77))));

  const Frame c = read_frame_image(dir_ / "colour.png");
  ASSERT_EQ(c.format, PixelFormat::Bgr24);
  ASSERT_EQ(c.width, 3);
  ASSERT_EQ(c.height, 2);
  BufferPool pool;
  const Frame luma = to_luma(c, pool);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 3; ++x) {
      EXPECT_EQ(at(c, x, y, 0), 40 * x);
      EXPECT_EQ(at(c, x, y, 1), 100 + y);
      EXPECT_EQ(at(c, x, y, 2), 200 - x);
      EXPECT_EQ(luma.data[static_cast<std::size_t>(y * 3 + x)],
                (77 * (200 - x) + 150 * (100 + y) + 29 * 40 * x + 128) >> 8)
          << x << "," << y;
    }
  }
  const Frame g = read_frame_image(dir_ / "grey.png");
  EXPECT_EQ(g.format, PixelFormat::Gray8);
  EXPECT_EQ(g.stride, 3);
  EXPECT_EQ(g.data.size(), 6u);
  EXPECT_EQ(g.data[4], 77);
}

// The committed replay frames decode to the same pixels as OpenCV reads.
TEST_F(FrameImage, ReplayFramesEqualOpenCvsDecoding) {
  const fs::path data = fs::path(WANDREC_SOURCE_DIR) / "data/replay/crescent";
  for (const char* name : {"frame_00000.png", "frame_00077.png"}) {
    const Frame f = read_frame_image(data / name);
    const cv::Mat m = cv::imread((data / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(m.type(), CV_8UC1);
    ASSERT_EQ(f.format, PixelFormat::Gray8);
    ASSERT_EQ(f.width, m.cols);
    ASSERT_EQ(f.height, m.rows);
    long differ = 0;
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x) differ += at(f, x, y) != m.at<std::uint8_t>(y, x);
    EXPECT_EQ(differ, 0) << name;
  }
}

// PNG kinds besides plain 8-bit grey and RGB: packed grey, grey with alpha,
// palette with transparency, RGBA, interlaced. Alpha is dropped.
TEST_F(FrameImage, PngOfEveryEightBitKind) {
  // 2-bit grey, 5x1: samples 0,1,2,3,2 -> 0,85,170,255,170.
  write_png_file(dir_ / "grey2.png", {5, 1, 2, PNG_COLOR_TYPE_GRAY}, {{0b00011011, 0b10000000}});
  const Frame g2 = read_frame_image(dir_ / "grey2.png");
  ASSERT_EQ(g2.format, PixelFormat::Gray8);
  ASSERT_EQ(g2.width, 5);
  const int want2[] = {0, 85, 170, 255, 170};
  for (int x = 0; x < 5; ++x) EXPECT_EQ(at(g2, x, 0), want2[x]) << x;

  write_png_file(dir_ / "grey-alpha.png", {2, 1, 8, PNG_COLOR_TYPE_GRAY_ALPHA}, {{9, 0, 200, 255}});
  const Frame ga = read_frame_image(dir_ / "grey-alpha.png");
  ASSERT_EQ(ga.format, PixelFormat::Gray8);
  EXPECT_EQ(at(ga, 0, 0), 9);
  EXPECT_EQ(at(ga, 1, 0), 200);

  PngSpec pal{3, 1, 8, PNG_COLOR_TYPE_PALETTE};
  pal.palette = {{10, 20, 30}, {200, 100, 50}};
  pal.trans = {0, 128};
  write_png_file(dir_ / "palette.png", pal, {{1, 0, 1}});
  const Frame p = read_frame_image(dir_ / "palette.png");
  ASSERT_EQ(p.format, PixelFormat::Bgr24);
  ASSERT_EQ(p.stride, 9);
  for (int x = 0; x < 3; ++x) {
    const png_color want = pal.palette[x == 1 ? 0 : 1];
    EXPECT_EQ(at(p, x, 0, 0), want.blue) << x;
    EXPECT_EQ(at(p, x, 0, 1), want.green) << x;
    EXPECT_EQ(at(p, x, 0, 2), want.red) << x;
  }

  write_png_file(dir_ / "rgba.png", {1, 1, 8, PNG_COLOR_TYPE_RGB_ALPHA}, {{1, 2, 3, 4}});
  const Frame rgba = read_frame_image(dir_ / "rgba.png");
  ASSERT_EQ(rgba.format, PixelFormat::Bgr24);
  EXPECT_EQ(at(rgba, 0, 0, 0), 3);
  EXPECT_EQ(at(rgba, 0, 0, 1), 2);
  EXPECT_EQ(at(rgba, 0, 0, 2), 1);

  // Interlaced (Adam7) 9x9 RGB: every pixel distinct, all passes used.
  PngSpec il{9, 9, 8, PNG_COLOR_TYPE_RGB, true};
  std::vector<std::vector<png_byte>> rows(9, std::vector<png_byte>(27));
  for (std::size_t y = 0; y < 9; ++y) {
    for (std::size_t x = 0; x < 9; ++x) {
      rows[y][3 * x] = static_cast<png_byte>(x);
      rows[y][3 * x + 1] = static_cast<png_byte>(y);
      rows[y][3 * x + 2] = static_cast<png_byte>(10 * y + x);
    }
  }
  write_png_file(dir_ / "interlaced.png", il, rows);
  const Frame f = read_frame_image(dir_ / "interlaced.png");
  ASSERT_EQ(f.format, PixelFormat::Bgr24);
  int wrong = 0;
  for (int y = 0; y < 9; ++y) {
    for (int x = 0; x < 9; ++x) {
      wrong += at(f, x, y, 0) != 10 * y + x || at(f, x, y, 1) != y || at(f, x, y, 2) != x;
    }
  }
  EXPECT_EQ(wrong, 0);
}

// JPEG through libjpeg-turbo: grey stays grey, colour is B,G,R; the samples
// are those OpenCV's decoder (the same library) gives for the same file.
TEST_F(FrameImage, GreyAndColourJpeg) {
  cv::Mat colour(16, 24, CV_8UC3);
  cv::Mat grey(16, 24, CV_8UC1);
  for (int y = 0; y < 16; ++y) {
    for (int x = 0; x < 24; ++x) {
      colour.at<cv::Vec3b>(y, x) = cv::Vec3b(8 * x, 12 * y, 255 - 5 * x);
      grey.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(10 * x + y);
    }
  }
  ASSERT_TRUE(cv::imwrite((dir_ / "colour.jpg").string(), colour, {cv::IMWRITE_JPEG_QUALITY, 95}));
  ASSERT_TRUE(cv::imwrite((dir_ / "grey.jpeg").string(), grey, {cv::IMWRITE_JPEG_QUALITY, 95}));
  // Read by content: a JPEG named .png is still a JPEG.
  fs::copy_file(dir_ / "colour.jpg", dir_ / "colour-named.png");
  for (const char* name : {"colour.jpg", "grey.jpeg", "colour-named.png"}) {
    const Frame f = read_frame_image(dir_ / name);
    const cv::Mat m = cv::imread((dir_ / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(f.format, m.channels() == 1 ? PixelFormat::Gray8 : PixelFormat::Bgr24) << name;
    ASSERT_EQ(f.width, 24);
    ASSERT_EQ(f.height, 16);
    int worst_vs_opencv = 0;
    int worst_vs_written = 0;
    const cv::Mat& written = m.channels() == 1 ? grey : colour;
    for (int y = 0; y < 16; ++y) {
      for (int x = 0; x < 24; ++x) {
        for (int c = 0; c < m.channels(); ++c) {
          worst_vs_opencv =
              std::max(worst_vs_opencv, std::abs(at(f, x, y, c) - m.ptr(y)[x * m.channels() + c]));
          worst_vs_written = std::max(
              worst_vs_written, std::abs(at(f, x, y, c) - written.ptr(y)[x * m.channels() + c]));
        }
      }
    }
    EXPECT_LE(worst_vs_opencv, 1) << name;
    EXPECT_LE(worst_vs_written, 12) << name;  // JPEG at quality 95
  }
}

// Netpbm: binary and plain grey and colour; colour stored R,G,B becomes B,G,R.
TEST_F(FrameImage, PgmAndPpm) {
  spit(dir_ / "binary.pgm",
       std::string("P5\n# made by hand\n3 2\n255\n") + "\x01\x02\x03\xfd\xfe\xff");
  const Frame b = read_frame_image(dir_ / "binary.pgm");
  ASSERT_EQ(b.format, PixelFormat::Gray8);
  ASSERT_EQ(b.width, 3);
  ASSERT_EQ(b.height, 2);
  EXPECT_EQ(at(b, 0, 0), 1);
  EXPECT_EQ(at(b, 2, 1), 255);

  spit(dir_ / "plain.pgm", "P2 2 1 200\n7 200\n");
  const Frame p = read_frame_image(dir_ / "plain.pgm");
  EXPECT_EQ(at(p, 0, 0), 7);
  EXPECT_EQ(at(p, 1, 0), 200);

  spit(dir_ / "binary.ppm", std::string("P6 2 1 255\n") + "\x0a\x14\x1e\x28\x32\x3c");
  const Frame c = read_frame_image(dir_ / "binary.ppm");
  ASSERT_EQ(c.format, PixelFormat::Bgr24);
  EXPECT_EQ(at(c, 0, 0, 0), 30);
  EXPECT_EQ(at(c, 0, 0, 2), 10);
  EXPECT_EQ(at(c, 1, 0, 0), 60);
  EXPECT_EQ(at(c, 1, 0, 1), 50);

  spit(dir_ / "plain.ppm", "P3\n1 1\n255\n1 2 3\n");
  const Frame pc = read_frame_image(dir_ / "plain.ppm");
  EXPECT_EQ(at(pc, 0, 0, 0), 3);
  EXPECT_EQ(at(pc, 0, 0, 2), 1);
}

// Every file that cannot be a frame is an InputError naming the file and
// saying what is wrong; none is read as a partial or scaled image.
TEST_F(FrameImage, RefusedFilesNameTheFileAndTheProblem) {
  spit(dir_ / "garbage.png", "not an image");
  spit(dir_ / "empty.png", "");
  ASSERT_TRUE(cv::imwrite((dir_ / "deep.png").string(), cv::Mat(4, 4, CV_16UC1, cv::Scalar(1000))));
  ASSERT_TRUE(cv::imwrite((dir_ / "deep-colour.png").string(),
                          cv::Mat(4, 4, CV_16UC3, cv::Scalar(1, 2, 3))));
  ASSERT_TRUE(cv::imwrite((dir_ / "bitmap.bmp").string(), cv::Mat(4, 4, CV_8UC1, cv::Scalar(1))));
  spit(dir_ / "deep.pgm", std::string("P5 1 1 65535\n") + "\x01\x02");
  spit(dir_ / "short.pgm", std::string("P5 4 4 255\n") + "\x01\x02");
  spit(dir_ / "huge.pgm", "P5 100000 1 255\n");
  spit(dir_ / "plain-bad.pgm", "P2 2 1 255\n7 x\n");
  spit(dir_ / "no-size.pgm", "P5\n");
  // A PNG and a JPEG cut in half.
  cv::Mat noise(64, 64, CV_8UC1);
  cv::randu(noise, 0, 255);
  ASSERT_TRUE(cv::imwrite((dir_ / "whole.png").string(), noise));
  ASSERT_TRUE(cv::imwrite((dir_ / "whole.jpg").string(), noise));
  for (const char* ext : {"png", "jpg"}) {
    const std::string whole = slurp(dir_ / ("whole." + std::string(ext)));
    spit(dir_ / ("cut." + std::string(ext)), whole.substr(0, whole.size() / 2));
  }
  // Headers claiming 8000x8000 pixels over a few bytes of data: refused
  // before the pixels are allocated.
  spit(dir_ / "huge-plain.pgm", "P2 8000 8000 255\n1 2 3\n");
  write_png_file(dir_ / "huge.png", {1, 1, 8, PNG_COLOR_TYPE_GRAY}, {{7}});
  std::string huge = slurp(dir_ / "huge.png");
  for (int i = 0; i < 2; ++i) {  // IHDR width and height, big-endian 8000
    huge[16 + 4 * i + 2] = static_cast<char>(8000 >> 8);
    huge[16 + 4 * i + 3] = static_cast<char>(8000 & 0xff);
  }
  std::uint32_t crc = 0xffffffffu;  // CRC-32 of the IHDR chunk's type and data
  for (int i = 12; i < 29; ++i) {
    crc ^= static_cast<std::uint8_t>(huge[i]);
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  crc = ~crc;
  for (int i = 0; i < 4; ++i) huge[29 + i] = static_cast<char>(crc >> (24 - 8 * i));
  spit(dir_ / "huge.png", huge);
  const std::vector<std::pair<std::string, std::string>> refused{
      {"garbage.png", "not a PNG, JPEG or PGM/PPM"},
      {"empty.png", "empty file"},
      {"deep.png", "16-bit samples"},
      {"deep-colour.png", "16-bit samples"},
      {"bitmap.bmp", "not a PNG, JPEG or PGM/PPM"},
      {"deep.pgm", "16-bit samples"},
      {"short.pgm", "ends inside the image"},
      {"huge.pgm", "out of range"},
      {"huge-plain.pgm", "ends inside the image"},
      {"huge.png", "too short for the size in its header"},
      {"plain-bad.pgm", "sample 2 of 2"},
      {"no-size.pgm", "header"},
      {"cut.png", "PNG does not decode"},
      {"cut.jpg", "JPEG"},
      {"missing.png", "cannot open"},
  };
  for (const auto& [name, problem] : refused) expect_input_error(dir_ / name, problem);
  expect_input_error(dir_, "is a directory");
}

}  // namespace
