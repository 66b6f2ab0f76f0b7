// SPDX-License-Identifier: MIT
#include "tracker/frame_set.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "common/atomic_file.hpp"
#include "common/number_format.hpp"

namespace wandrec::tracker {

std::vector<FrameEntry> read_frame_set(const std::filesystem::path& dir) {
  const std::filesystem::path csv = dir / "frames.csv";
  std::ifstream in(csv, std::ios::binary);
  if (!in) throw std::runtime_error(csv.string() + ": cannot open");
  std::vector<FrameEntry> out;
  std::string line;
  std::size_t lineno = 0;
  bool header = false;
  auto fail = [&](std::size_t col, const std::string& msg) {
    throw std::runtime_error(csv.string() + ":" + std::to_string(lineno) + ":" +
                             std::to_string(col) + ": " + msg);
  };
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      if (line != "t,file") fail(1, "header must be t,file (got \"" + line + "\")");
      header = true;
      continue;
    }
    const std::size_t comma = line.find(',');
    if (comma == std::string::npos) fail(1, "expected two columns t,file");
    const std::string ts = line.substr(0, comma);
    const std::string file = line.substr(comma + 1);
    errno = 0;
    char* end = nullptr;
    const double t = std::strtod(ts.c_str(), &end);
    if (ts.empty() || end != ts.c_str() + ts.size() || errno == ERANGE || !std::isfinite(t)) {
      fail(1, "not a finite time: \"" + ts + "\"");
    }
    if (file.empty() || file.find(',') != std::string::npos) fail(comma + 2, "bad file name");
    if (!out.empty() && !(t > out.back().t)) fail(1, "t must increase strictly");
    out.push_back({t, dir / file});
  }
  if (!header) throw std::runtime_error(csv.string() + ":1:1: empty file (no header)");
  return out;
}

cv::Mat load_gray(const std::filesystem::path& file) {
  cv::Mat im = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (im.empty()) throw std::runtime_error(file.string() + ": cannot read image");
  if (im.depth() != CV_8U) throw std::runtime_error(file.string() + ": not an 8-bit image");
  if (im.channels() == 3)
    cv::cvtColor(im, im, cv::COLOR_BGR2GRAY);
  else if (im.channels() == 4)
    cv::cvtColor(im, im, cv::COLOR_BGRA2GRAY);
  else if (im.channels() != 1)
    throw std::runtime_error(file.string() + ": unsupported channel count");
  return im;
}

void write_png(const std::filesystem::path& file, const cv::Mat& image) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", image, buf, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw std::runtime_error(file.string() + ": PNG encoding failed");
  }
  write_file_atomic(file, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

void write_frame_set(const std::filesystem::path& dir, const std::vector<FrameEntry>& frames) {
  std::string out = "t,file\n";
  for (const auto& f : frames) out += format_double(f.t) + "," + f.file.generic_string() + "\n";
  write_file_atomic(dir / "frames.csv", out);
}

}  // namespace wandrec::tracker
