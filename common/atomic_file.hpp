// SPDX-License-Identifier: MIT
#pragma once
// Crash-safe file writing: the content goes to a temporary file in the same
// directory, is fsync'ed, renamed over the target and the directory fsync'ed,
// so a reader (or a power cut) sees the old file or the new one, never half.
#include <filesystem>
#include <string_view>

namespace wandrec {

// Throws std::runtime_error naming the path on any failure (the temporary
// file is removed then).
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

// fsync a directory so a rename or create inside it survives a power cut.
void fsync_directory(const std::filesystem::path& dir);

}  // namespace wandrec
