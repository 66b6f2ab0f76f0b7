// SPDX-License-Identifier: MIT
#pragma once
// `wandrec calibrate world` (cmd_calibrate_world.cpp), a subcommand of
// `wandrec calibrate` (cmd_calibrate.cpp adds it).
#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <string>

namespace wandrec::tools {

void add_calibrate_world(CLI::App& calibrate);

// The camera TOML `text` with its [world_from_camera] table (if any)
// replaced by one holding T, preceded by the `comment` lines; every other
// line is kept as written.
std::string with_world_from_camera(const std::string& text, const Eigen::Isometry3d& T,
                                   const std::string& comment);

}  // namespace wandrec::tools
