// SPDX-License-Identifier: MIT
#pragma once
// Image files of a frame directory (the list itself, frames.csv, is
// drivers/replay/frame_list.hpp): loading as 8-bit grey and writing PNG.
#include <filesystem>
#include <opencv2/core.hpp>

namespace wandrec::tracker {

// Loads an 8-bit grey image (a colour file is converted); throws naming the file.
cv::Mat load_gray(const std::filesystem::path& file);
// Encodes `image` as PNG and writes it atomically.
void write_png(const std::filesystem::path& file, const cv::Mat& image);

}  // namespace wandrec::tracker
