// SPDX-License-Identifier: MIT
#pragma once
// Writing the images of a frame directory (`wandrec render`). The list,
// frames.csv, is drivers/replay/frame_list.hpp; reading an image is
// drivers/replay/frame_image.hpp.
#include <filesystem>
#include <opencv2/core.hpp>

namespace wandrec::tracker {

// Encodes `image` as PNG and writes it atomically.
void write_png(const std::filesystem::path& file, const cv::Mat& image);

}  // namespace wandrec::tracker
