// SPDX-License-Identifier: MIT
#include "tracker/camera_model.hpp"

#include <cmath>
#include <sstream>

#include "common/number_format.hpp"

namespace wandrec::tracker {

bool CameraModel::has_distortion() const {
  for (double d : dist) {
    if (d != 0.0) return true;
  }
  return false;
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z();
  const double y = p.y() / p.z();
  const double r2 = x * x + y * y;
  const double k1 = dist[0], k2 = dist[1], p1 = dist[2], p2 = dist[3], k3 = dist[4];
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

CameraModel camera_model_from_toml(wandrec::TomlReader& r) {
  CameraModel c;
  auto need = [&r](const char* key) {
    auto v = r.get_double(key);
    if (!v) r.fail("", std::string("missing key ") + key);
    if (!std::isfinite(*v)) r.fail(key, "must be finite");
    return *v;
  };
  auto w = r.get_int("width");
  auto h = r.get_int("height");
  if (!w) r.fail("", "missing key width");
  if (!h) r.fail("", "missing key height");
  if (*w < 8 || *w > 16384) r.fail("width", "must be 8..16384 pixels");
  if (*h < 8 || *h > 16384) r.fail("height", "must be 8..16384 pixels");
  c.width = static_cast<int>(*w);
  c.height = static_cast<int>(*h);
  c.fx = need("fx");
  c.fy = need("fy");
  c.cx = need("cx");
  c.cy = need("cy");
  if (!(c.fx > 0.0)) r.fail("fx", "must be > 0");
  if (!(c.fy > 0.0)) r.fail("fy", "must be > 0");
  if (c.cx < 0.0 || c.cx > c.width) r.fail("cx", "must lie inside the image (0..width)");
  if (c.cy < 0.0 || c.cy > c.height) r.fail("cy", "must lie inside the image (0..height)");
  if (auto d = r.numbers("distortion", 5)) {
    for (std::size_t i = 0; i < 5; ++i) {
      if (!std::isfinite((*d)[i])) r.fail("distortion", "must be finite");
      c.dist[i] = (*d)[i];
    }
  }
  if (auto wc = r.table("world_from_camera")) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    if (auto p = wc->numbers("position_mm", 3))
      T.translation() = Eigen::Vector3d((*p)[0], (*p)[1], (*p)[2]);
    if (auto q = wc->numbers("quaternion", 4)) {
      Eigen::Quaterniond qq((*q)[0], (*q)[1], (*q)[2], (*q)[3]);
      const double n = qq.norm();
      if (!(std::abs(n - 1.0) < 1e-3))
        wc->fail("quaternion", "must be a unit quaternion [w, x, y, z]");
      T.linear() = qq.normalized().toRotationMatrix();
    }
    wc->finish();
    c.world_from_camera = T;
  }
  r.finish();
  return c;
}

CameraModel load_camera_model(const std::filesystem::path& path) {
  toml::table t = wandrec::parse_toml_file(path);
  wandrec::TomlReader r(t, path.string());
  return camera_model_from_toml(r);
}

std::string camera_model_to_toml(const CameraModel& c, const std::string& comment) {
  std::ostringstream os;
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) os << "# " << line << "\n";
  os << "width = " << c.width << "\n";
  os << "height = " << c.height << "\n";
  os << "fx = " << format_double(c.fx) << "\n";
  os << "fy = " << format_double(c.fy) << "\n";
  os << "cx = " << format_double(c.cx) << "\n";
  os << "cy = " << format_double(c.cy) << "\n";
  os << "distortion = [";
  for (std::size_t i = 0; i < 5; ++i) os << (i ? ", " : "") << format_double(c.dist[i]);
  os << "]  # k1 k2 p1 p2 k3\n";
  if (c.world_from_camera) {
    const Eigen::Vector3d p = c.world_from_camera->translation();
    const Eigen::Quaterniond q(c.world_from_camera->linear());
    os << "\n[world_from_camera]\n";
    os << "position_mm = [" << format_double(p.x()) << ", " << format_double(p.y()) << ", "
       << format_double(p.z()) << "]\n";
    os << "quaternion = [" << format_double(q.w()) << ", " << format_double(q.x()) << ", "
       << format_double(q.y()) << ", " << format_double(q.z()) << "]\n";
  }
  return os.str();
}

}  // namespace wandrec::tracker
