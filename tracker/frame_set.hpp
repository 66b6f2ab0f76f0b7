// SPDX-License-Identifier: MIT
#pragma once
// A directory of frames: image files plus frames.csv with the header `t,file`
// (t in s, strictly increasing; file relative to the directory). Written by
// `wandrec render`, read by `wandrec track`, `wandrec calibrate` and the
// replay frame source.
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace wandrec::tracker {

struct FrameEntry {
  double t = 0.0;
  std::filesystem::path file;  // absolute or relative to the cwd (dir joined)
};

// Throws std::runtime_error "DIR/frames.csv:line:col: message".
std::vector<FrameEntry> read_frame_set(const std::filesystem::path& dir);
// Loads an 8-bit grey image (a colour file is converted); throws naming the file.
cv::Mat load_gray(const std::filesystem::path& file);
// Encodes `image` as PNG and writes it atomically.
void write_png(const std::filesystem::path& file, const cv::Mat& image);
// Writes DIR/frames.csv atomically; `files` are relative to dir.
void write_frame_set(const std::filesystem::path& dir, const std::vector<FrameEntry>& frames);

}  // namespace wandrec::tracker
