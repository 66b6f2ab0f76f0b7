// SPDX-License-Identifier: MIT
#include "tracker/frame_set.hpp"

#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

#include "common/atomic_file.hpp"

namespace wandrec::tracker {

void write_png(const std::filesystem::path& file, const cv::Mat& image) {
  std::vector<unsigned char> buf;
  if (!cv::imencode(".png", image, buf, {cv::IMWRITE_PNG_COMPRESSION, 9})) {
    throw std::runtime_error(file.string() + ": PNG encoding failed");
  }
  write_file_atomic(file, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

}  // namespace wandrec::tracker
