// SPDX-License-Identifier: MIT
#include "tracker/cube_model.hpp"

#include <cmath>
#include <map>
#include <optional>
#include <stdexcept>

#include "tracker/tag_family.hpp"

namespace wandrec::tracker {
namespace {

std::optional<Eigen::Vector3d> parse_axis(const std::string& s) {
  static const std::map<std::string, Eigen::Vector3d> axes{
      {"+x", Eigen::Vector3d::UnitX()}, {"-x", -Eigen::Vector3d::UnitX()},
      {"+y", Eigen::Vector3d::UnitY()}, {"-y", -Eigen::Vector3d::UnitY()},
      {"+z", Eigen::Vector3d::UnitZ()}, {"-z", -Eigen::Vector3d::UnitZ()}};
  auto it = axes.find(s);
  if (it == axes.end()) return std::nullopt;
  return it->second;
}

Eigen::Vector3d default_up(const Eigen::Vector3d& normal) {
  return std::abs(normal.z()) > 0.5 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
}

struct FamilyGeometry {
  int total = 0;
  int black = 0;
  unsigned ncodes = 0;
};

FamilyGeometry family_geometry(const std::string& name) {
  TagFamilyPtr f = make_tag_family(name);
  return {f->total_width, f->width_at_border, f->ncodes};
}

// Checks everything except the per-face rules that need a TOML position;
// returns the problem (empty when fine) and the offending face index (-1:
// whole model).
std::pair<std::string, int> check(const CubeModel& m) {
  if (!is_tag_family(m.family)) {
    std::string names;
    for (const auto& n : tag_family_names()) names += (names.empty() ? "" : ", ") + n;
    return {"unknown family \"" + m.family + "\" (known: " + names + ")", -1};
  }
  if (!(m.edge_mm > 0.0) || !std::isfinite(m.edge_mm)) return {"edge_mm must be > 0", -1};
  if (!(m.tag_size_mm > 0.0) || !std::isfinite(m.tag_size_mm))
    return {"tag_size_mm must be > 0", -1};
  const FamilyGeometry g = family_geometry(m.family);
  const double outer = m.tag_size_mm * g.total / g.black;
  if (outer > m.edge_mm + 1e-9) {
    return {"tag_size_mm " + std::to_string(m.tag_size_mm) + " with its border (" +
                std::to_string(outer) + " mm) does not fit on a face of edge_mm " +
                std::to_string(m.edge_mm),
            -1};
  }
  if (m.faces.empty()) return {"no faces", -1};
  std::map<int, std::size_t> ids;
  for (std::size_t i = 0; i < m.faces.size(); ++i) {
    const CubeFace& f = m.faces[i];
    const int idx = static_cast<int>(i);
    if (f.id < 0 || static_cast<unsigned>(f.id) >= g.ncodes) {
      return {"id " + std::to_string(f.id) + " is not in family " + m.family + " (0.." +
                  std::to_string(g.ncodes - 1) + ")",
              idx};
    }
    auto [it, inserted] = ids.emplace(f.id, i);
    if (!inserted) {
      return {"duplicate tag id " + std::to_string(f.id) + " (also faces[" +
                  std::to_string(it->second) + "])",
              idx};
    }
    if (std::abs(f.normal.dot(f.up)) > 1e-9) return {"up must be perpendicular to normal", idx};
    const double half = m.edge_mm / 2.0;
    if (std::abs(f.offset_mm.x()) + outer / 2.0 > half + 1e-9 ||
        std::abs(f.offset_mm.y()) + outer / 2.0 > half + 1e-9) {
      return {"offset_mm moves the tag off its face", idx};
    }
    for (std::size_t j = 0; j < i; ++j) {
      if ((m.faces[j].normal - f.normal).norm() < 1e-9) {
        return {"two tags on the same face (also faces[" + std::to_string(j) + "])", idx};
      }
    }
  }
  return {"", -1};
}

void derive(CubeModel& m) {
  for (CubeFace& f : m.faces) {
    const Eigen::Vector3d z = -f.normal;
    const Eigen::Vector3d y = -f.up;
    const Eigen::Vector3d x = y.cross(z);
    Eigen::Matrix3d r;
    r.col(0) = x;
    r.col(1) = y;
    r.col(2) = z;
    f.cube_from_tag = Eigen::Isometry3d::Identity();
    f.cube_from_tag.linear() = r;
    f.cube_from_tag.translation() =
        f.normal * (m.edge_mm / 2.0) + x * f.offset_mm.x() + y * f.offset_mm.y();
  }
}

}  // namespace

const CubeFace* CubeModel::face(int id) const {
  for (const auto& f : faces) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

Eigen::Vector3d CubeModel::tag_corner(int k) const {
  const double h = tag_size_mm / 2.0;
  static constexpr std::array<std::array<double, 2>, 4> sign{{{-1, 1}, {1, 1}, {1, -1}, {-1, -1}}};
  const auto& s = sign[static_cast<std::size_t>(k & 3)];
  return {s[0] * h, s[1] * h, 0.0};
}

Eigen::Vector3d CubeModel::corner_in_cube(const CubeFace& f, int k) const {
  return f.cube_from_tag * tag_corner(k);
}

CubeModel default_cube_model(double edge_mm, double tag_size_mm, const std::string& family) {
  CubeModel m;
  m.family = family;
  m.edge_mm = edge_mm;
  m.tag_size_mm = tag_size_mm;
  const std::array<Eigen::Vector3d, 6> normals{Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitX(),
                                               Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY(),
                                               Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
  for (int i = 0; i < 6; ++i) {
    CubeFace f;
    f.id = i;
    f.normal = normals[static_cast<std::size_t>(i)];
    f.up = default_up(f.normal);
    m.faces.push_back(f);
  }
  finalize_cube_model(m);
  return m;
}

void finalize_cube_model(CubeModel& m) {
  auto [problem, face] = check(m);
  if (!problem.empty()) {
    throw std::invalid_argument(face >= 0 ? "faces[" + std::to_string(face) + "]: " + problem
                                          : problem);
  }
  derive(m);
}

CubeModel cube_model_from_toml(wandrec::TomlReader& r) {
  CubeModel m;
  m.family = r.get("family", m.family);
  m.tag_size_mm = r.get("tag_size_mm", m.tag_size_mm);
  m.edge_mm = r.get("edge_mm", m.edge_mm);
  const toml::array* faces = r.array("faces");
  std::vector<wandrec::TomlReader> face_readers;
  std::vector<std::string> face_keys;
  if (faces == nullptr) {
    m.faces = default_cube_model(50.0, 40.0, "tag36h11").faces;
  } else {
    for (std::size_t i = 0; i < faces->size(); ++i) {
      const toml::node& node = *faces->get(i);
      const std::string key = "faces[" + std::to_string(i) + "]";
      const toml::table* t = node.as_table();
      if (t == nullptr) r.fail_at(node, key, "expected a table ([[faces]])");
      face_readers.emplace_back(*t, r.source(), r.full_key(key));
      wandrec::TomlReader& fr = face_readers.back();
      CubeFace f;
      auto id = fr.get_int("id");
      if (!id) fr.fail("", "missing key id");
      if (*id < 0 || *id > 1000000) fr.fail("id", "must be a tag id >= 0");
      f.id = static_cast<int>(*id);
      const std::string normal = fr.get("normal", "");
      auto n = parse_axis(normal);
      if (!n) fr.fail(normal.empty() ? "" : "normal", "normal must be one of +x -x +y -y +z -z");
      f.normal = *n;
      if (fr.has("up")) {
        auto u = parse_axis(fr.get("up", ""));
        if (!u) fr.fail("up", "must be one of +x -x +y -y +z -z");
        if (std::abs(u->dot(f.normal)) > 0.5) fr.fail("up", "must be perpendicular to normal");
        f.up = *u;
      } else {
        f.up = default_up(f.normal);
      }
      if (auto off = fr.numbers("offset_mm", 2)) f.offset_mm = {(*off)[0], (*off)[1]};
      fr.finish();
      m.faces.push_back(f);
    }
  }
  // Whole-model checks, each reported at the key it concerns.
  auto [problem, face] = check(m);
  if (!problem.empty()) {
    if (face >= 0) {
      wandrec::TomlReader& fr = face_readers[static_cast<std::size_t>(face)];
      const char* key = problem.rfind("id ", 0) == 0 || problem.rfind("duplicate", 0) == 0 ? "id"
                        : problem.rfind("offset", 0) == 0 ? "offset_mm"
                        : problem.rfind("up", 0) == 0     ? "up"
                                                          : "normal";
      fr.fail(key, problem);
    }
    const char* key = problem.rfind("unknown family", 0) == 0 ? "family"
                      : problem.rfind("edge_mm", 0) == 0      ? "edge_mm"
                      : problem.rfind("no faces", 0) == 0     ? "faces"
                                                              : "tag_size_mm";
    r.fail(key, problem);
  }
  r.finish();
  derive(m);
  return m;
}

CubeModel load_cube_model(const std::filesystem::path& path) {
  toml::table t = wandrec::parse_toml_file(path);
  wandrec::TomlReader r(t, path.string());
  return cube_model_from_toml(r);
}

}  // namespace wandrec::tracker
