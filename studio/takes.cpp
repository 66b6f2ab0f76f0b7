// SPDX-License-Identifier: MIT
// Take discovery and path confinement (takes.hpp).
#include "studio/takes.hpp"

#include <algorithm>
#include <fstream>

#include "common/csv_reader.hpp"

namespace wandrec::studio {
namespace fs = std::filesystem;

namespace {

bool is_output_name(const std::string& name) {
  return name == "optimized.csv" || name == "reproduced.csv" || name == "keyframes.csv";
}

bool is_export_dir(const fs::path& dir) {
  const std::string name = dir.filename().string();
  return name == "studio" || name == "out" || (name.size() > 7 && name.ends_with(".studio"));
}

bool inside(const fs::path& root, const fs::path& p) {
  auto r = root.begin();
  auto q = p.begin();
  for (; r != root.end(); ++r, ++q) {
    if (q == p.end() || *r != *q) return false;
  }
  return true;
}

std::string relative_id(const fs::path& root, const fs::path& p) {
  const std::string id = p.lexically_relative(root).generic_string();
  return id.empty() ? "." : id;
}

Take dir_take(const fs::path& root, const fs::path& dir) {
  Take t;
  t.id = relative_id(root, dir);
  t.dir = dir;
  t.samples = dir / "samples.csv";
  t.export_dir = dir / "studio";
  t.session_id = dir.filename().string();
  return t;
}

Take file_take(const fs::path& root, const fs::path& file) {
  Take t;
  t.id = relative_id(root, file);
  t.dir = file.parent_path();
  t.samples = file;
  t.export_dir = file.parent_path() / (file.stem().string() + ".studio");
  t.session_id = file.stem().string();
  return t;
}

std::vector<fs::path> sorted_entries(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Takes of `dir` and of its sub-directories down to `depth` more levels.
// Entries whose real path (links followed) leaves the root are skipped.
void scan(const fs::path& root, const fs::path& dir, int depth, std::vector<Take>& out) {
  std::error_code ec;
  if (fs::is_regular_file(dir / "samples.csv", ec) &&
      inside(root, fs::weakly_canonical(dir / "samples.csv", ec))) {
    out.push_back(dir_take(root, dir));
    return;
  }
  for (const fs::path& p : sorted_entries(dir)) {
    if (!inside(root, fs::weakly_canonical(p, ec))) continue;
    if (fs::is_directory(p, ec)) {
      if (depth > 0 && !is_export_dir(p)) scan(root, p, depth - 1, out);
    } else if (p.extension() == ".csv" && !is_output_name(p.filename().string()) &&
               is_pose_csv(p)) {
      out.push_back(file_take(root, p));
    }
  }
}

}  // namespace

bool is_pose_csv(const fs::path& file) {
  // The header alone, read by the CSV rules (CsvTable) from the first line
  // that is neither blank nor a comment: the file may be long.
  std::ifstream in(file, std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    if (line.size() > CsvTable::kMaxLineBytes) return false;
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    try {
      const CsvTable header = CsvTable::parse(line, file.string());
      for (const char* want : {"t", "x", "y", "z"}) {
        if (!header.find(want)) return false;
      }
      return true;
    } catch (const InputError&) {
      return false;
    }
  }
  return false;
}

Takes::Takes(const fs::path& path) {
  std::error_code ec;
  const fs::path real = fs::canonical(path, ec);
  if (ec) throw std::runtime_error(path.string() + ": " + ec.message());
  if (fs::is_regular_file(real)) {
    if (!is_pose_csv(real))
      throw std::runtime_error(path.string() + ": not a pose CSV (header t,x,y,z,...)");
    root_ = real.parent_path();
    takes_.push_back(file_take(root_, real));
    return;
  }
  if (!fs::is_directory(real))
    throw std::runtime_error(path.string() + ": neither a file nor a directory");
  root_ = real;
  scan(root_, root_, 2, takes_);
  if (takes_.empty())
    throw std::runtime_error(path.string() +
                             ": no take (no samples.csv and no pose CSV one or two levels down)");
}

fs::path Takes::resolve(const std::string& relative) const {
  if (relative.find('\0') != std::string::npos) throw OutsideRoot("path with a NUL byte refused");
  const fs::path rel(relative);
  if (rel.is_absolute() || rel.has_root_name() || rel.has_root_directory())
    throw OutsideRoot(relative + ": absolute paths are refused");
  for (const fs::path& part : rel) {
    if (part == "..") throw OutsideRoot(relative + ": '..' is refused");
  }
  std::error_code ec;
  const fs::path real = fs::weakly_canonical(root_ / rel, ec);
  if (ec || !inside(root_, real))
    throw OutsideRoot(relative + ": outside the served directory, refused");
  return real;
}

const Take& Takes::find(const std::string& id) const {
  const fs::path real = resolve(id);
  for (const Take& t : takes_) {
    if (t.id == id || fs::path(t.id == "." ? root_ : root_ / t.id) == real) return t;
  }
  throw NoSuchTake(id + ": no such take");
}

}  // namespace wandrec::studio
