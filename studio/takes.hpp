// SPDX-License-Identifier: MIT
#pragma once
// The takes the studio serves, and the confinement of every path a request
// names to the served directory.
//
// The served PATH is one of:
//  - a pose CSV file: the one take; the served directory is its folder;
//  - a session directory of the daemon's spool (holds samples.csv): one take;
//  - a spool (sessions/<id>/samples.csv), a directory of sessions
//    (<id>/samples.csv) or a receiver's directory (<session id>/<file>.csv):
//    every session directory with a samples.csv and every pose CSV (header
//    with t,x,y,z) one or two levels down is a take.
// The pipeline's own outputs (optimized.csv, reproduced.csv, keyframes.csv)
// and the studio's export folders are never takes.
//
// A take is named by its path relative to the served directory ("." for
// the directory itself), '/'-separated. resolve() refuses absolute paths,
// "..", and anything whose real path (symbolic links followed) leaves the
// served directory. Exports go to the take's studio folder inside it.
// A Takes object is immutable after construction; safe from any thread.
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace wandrec::studio {

// A request named a path outside the served directory (HTTP 403).
class OutsideRoot : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A request named no take (HTTP 404).
class NoSuchTake : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Take {
  std::string id;                    // relative to the served directory, '/'-separated
  std::filesystem::path samples;     // the pose CSV (absolute)
  std::filesystem::path dir;         // the folder holding the take's files (absolute)
  std::filesystem::path export_dir;  // where the studio writes: <dir>/studio or <stem>.studio
  std::string session_id;            // name for uploads (session directory or file stem)
};

class Takes {
 public:
  // Scans `path` (file or directory). Throws std::runtime_error naming the
  // path when it does not exist or holds no take.
  explicit Takes(const std::filesystem::path& path);

  const std::filesystem::path& root() const { return root_; }
  const std::vector<Take>& list() const { return takes_; }

  // The absolute path of `relative` inside the served directory; throws
  // OutsideRoot when it is absolute, has a ".." part or leads outside.
  std::filesystem::path resolve(const std::string& relative) const;
  // The take named `id` (after resolve()); throws OutsideRoot or NoSuchTake.
  const Take& find(const std::string& id) const;

 private:
  std::filesystem::path root_;  // canonical
  std::vector<Take> takes_;
};

// True if the first non-comment line of `file` is a header naming t, x, y, z.
bool is_pose_csv(const std::filesystem::path& file);

}  // namespace wandrec::studio
