#pragma once
// Pose files of the tracker and renderer (CSV, header line first, '#' lines
// and blank lines ignored):
//   t,x,y,z,qw,qx,qy,qz   t in s, position in mm, unit quaternion
//   t,x,y,z,rx,ry,rz      rotation vector (axis * angle, rad) instead
// Readers check the header, the column count, numbers, strictly increasing
// t and unit quaternions, and name file:line:column on error.
// (Local reader until pipeline/csv.hpp offers one for these files.)
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/sample.hpp"

namespace wandrec::tracker {

// Throws std::runtime_error "file:line:col: message".
pipeline::Samples read_pose_csv(const std::filesystem::path& path);
pipeline::Samples parse_pose_csv(const std::string& text, const std::string& source);
// Writes t,x,y,z,qw,qx,qy,qz with round-trip numbers, atomically.
void write_pose_csv(const std::filesystem::path& path, const pipeline::Samples& samples);
std::string format_pose_csv(const pipeline::Samples& samples);

}  // namespace wandrec::tracker
