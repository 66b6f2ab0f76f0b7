// SPDX-License-Identifier: MIT
#pragma once
// AprilTag families by name, owned RAII-style, and tag bitmaps. The family
// object is immutable after creation and may be shared by several detectors
// (read-only) as long as it outlives them.
#include <apriltag/apriltag.h>

#include <memory>
#include <string>
#include <vector>

namespace wandrec::tracker {

struct TagFamilyDeleter {
  void operator()(apriltag_family_t* f) const;
};
using TagFamilyPtr = std::unique_ptr<apriltag_family_t, TagFamilyDeleter>;

// Names accepted by make_tag_family ("tag36h11", "tag25h9", "tag16h5",
// "tagStandard41h12", "tagStandard52h13").
const std::vector<std::string>& tag_family_names();
bool is_tag_family(const std::string& name);
// Throws std::invalid_argument for an unknown name.
TagFamilyPtr make_tag_family(const std::string& name);

// A tag's bitmap as the family defines it (total_width x total_width cells,
// 0 = black, 255 = white, white outer border included). Row-major.
struct TagBitmap {
  int size = 0;                      // cells per side (family total_width)
  int black_cells = 0;               // cells across the detected black square (width_at_border)
  std::vector<unsigned char> cells;  // size * size
  unsigned char at(int col, int row) const {
    return cells[static_cast<std::size_t>(row * size + col)];
  }
};
TagBitmap tag_bitmap(const apriltag_family_t& family, int id);

}  // namespace wandrec::tracker
