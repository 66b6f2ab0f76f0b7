// SPDX-License-Identifier: MIT
#include "tracker/tag_family.hpp"

#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace wandrec::tracker {

void TagFamilyDeleter::operator()(apriltag_family_t* f) const {
  if (f == nullptr) return;
  const std::string name = f->name;
  if (name == "tag36h11")
    tag36h11_destroy(f);
  else if (name == "tag25h9")
    tag25h9_destroy(f);
  else if (name == "tag16h5")
    tag16h5_destroy(f);
  else if (name == "tagStandard41h12")
    tagStandard41h12_destroy(f);
  else if (name == "tagStandard52h13")
    tagStandard52h13_destroy(f);
}

const std::vector<std::string>& tag_family_names() {
  static const std::vector<std::string> names{"tag36h11", "tag25h9", "tag16h5", "tagStandard41h12",
                                              "tagStandard52h13"};
  return names;
}

bool is_tag_family(const std::string& name) {
  for (const auto& n : tag_family_names()) {
    if (n == name) return true;
  }
  return false;
}

TagFamilyPtr make_tag_family(const std::string& name) {
  if (name == "tag36h11") return TagFamilyPtr(tag36h11_create());
  if (name == "tag25h9") return TagFamilyPtr(tag25h9_create());
  if (name == "tag16h5") return TagFamilyPtr(tag16h5_create());
  if (name == "tagStandard41h12") return TagFamilyPtr(tagStandard41h12_create());
  if (name == "tagStandard52h13") return TagFamilyPtr(tagStandard52h13_create());
  throw std::invalid_argument("unknown AprilTag family \"" + name + "\"");
}

TagBitmap tag_bitmap(const apriltag_family_t& family, int id) {
  if (id < 0 || static_cast<unsigned>(id) >= family.ncodes) {
    throw std::out_of_range("tag id " + std::to_string(id) + " is not in family " + family.name);
  }
  // apriltag_to_image takes a non-const family but does not modify it.
  image_u8_t* im = apriltag_to_image(const_cast<apriltag_family_t*>(&family), id);
  TagBitmap b;
  b.size = im->width;
  b.black_cells = family.width_at_border;
  b.cells.resize(static_cast<std::size_t>(im->width * im->height));
  for (int r = 0; r < im->height; ++r) {
    std::memcpy(&b.cells[static_cast<std::size_t>(r * im->width)], im->buf + r * im->stride,
                static_cast<std::size_t>(im->width));
  }
  std::free(im->buf);
  std::free(im);
  return b;
}

}  // namespace wandrec::tracker
