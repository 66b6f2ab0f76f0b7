// SPDX-License-Identifier: MIT
#pragma once
// Sample files (docs/formats.md). Reading: a header naming the columns,
// required t,x,y,z; optional qw,qx,qy,qz (unit quaternion) or rx,ry,rz
// (Euler, rad, see orientation.hpp); when both are present the quaternion is
// used. Other columns (e.g. vx,vy,vz) are ignored; velocity is recomputed by
// the pipeline. The line rules are common/csv_reader.hpp's; any malformed
// row is an InputError "file:line:col: message"; time must strictly increase. Writing is atomic and
// every number is the shortest text that reads back exactly (wandrec::format_double).
#include <filesystem>
#include <string>
#include <string_view>

#include "common/input_error.hpp"
#include "pipeline/sample.hpp"

namespace wandrec::pipeline {

// Times as in the file (seconds; the nearest double to each decimal).
Samples read_samples_csv(const std::filesystem::path& path);
// Same, from text; `source` names it in messages.
Samples parse_samples_csv(std::string_view text, const std::string& source);

// The file as a Recording: times read as exact integer nanoseconds and
// subtracted in integers, so a sample's time since the first prints back
// with the file's own decimals, even beside epoch stamps.
Recording read_recording_csv(const std::filesystem::path& path);
Recording parse_recording_csv(std::string_view text, const std::string& source);

struct CsvWriteOptions {
  bool quaternion = true;  // qw,qx,qy,qz
  bool euler = true;       // rx,ry,rz (rad)
  bool velocity = true;    // vx,vy,vz (mm/s)
};

std::string format_samples_csv(const Samples& samples, const CsvWriteOptions& opt = {});
void write_samples_csv(const std::filesystem::path& path, const Samples& samples,
                       const CsvWriteOptions& opt = {});

// The keyframe table (keyframes.csv, and emit's NAME.keyframes.csv): index
// (into the optimised samples), reason, the sample columns as above without
// vx,vy,vz, then (opt.velocity) vx_in,vy_in,vz_in (arriving: v_in at a
// break, else v) and vx_out,vy_out,vz_out (leaving: v).
std::string format_keyframes_csv(const Keyframes& keyframes, const CsvWriteOptions& opt = {});
void write_keyframes_csv(const std::filesystem::path& path, const Keyframes& keyframes,
                         const CsvWriteOptions& opt = {});

}  // namespace wandrec::pipeline
