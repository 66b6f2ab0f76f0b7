// SPDX-License-Identifier: MIT
#pragma once
// A frame directory: the images plus frames.csv, the list of them, with the
// header `t,file` (docs/formats.md, "frames.csv"). Written by `wandrec
// render`; read by the replay frame source, `wandrec track` and `wandrec
// calibrate`, all with the one rule set of read_frame_list.
#include <filesystem>
#include <vector>

namespace wandrec::drivers {

struct FrameEntry {
  double t = 0.0;              // s, >= 0, strictly increasing
  std::filesystem::path file;  // the directory joined with the listed name
};

// Reads DIR/frames.csv (common/csv_reader.hpp rules): the header must be
// exactly t,file; t a finite number >= 0 that strictly increases; file a
// non-empty name of a regular file, relative to DIR; at least one row.
// Any failure is an InputError "DIR/frames.csv:line:column: message".
std::vector<FrameEntry> read_frame_list(const std::filesystem::path& dir);

// Writes DIR/frames.csv atomically; each entry's `file` is written as
// given (relative to dir), times in the shortest exact form.
void write_frame_list(const std::filesystem::path& dir, const std::vector<FrameEntry>& frames);

}  // namespace wandrec::drivers
