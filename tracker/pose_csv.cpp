#include "tracker/pose_csv.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/atomic_file.hpp"
#include "common/number_format.hpp"

namespace wandrec::tracker {
namespace {

struct Field {
  std::string text;
  std::size_t column = 1;
};

std::vector<Field> split(const std::string& line) {
  std::vector<Field> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string f =
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t b = f.find_first_not_of(" \t");
    const std::size_t e = f.find_last_not_of(" \t\r");
    out.push_back({b == std::string::npos ? "" : f.substr(b, e - b + 1), start + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

pipeline::Samples parse_pose_csv(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::string line;
  std::size_t lineno = 0;
  auto fail = [&](std::size_t col, const std::string& msg) -> void {
    throw std::runtime_error(source + ":" + std::to_string(lineno) + ":" + std::to_string(col) +
                             ": " + msg);
  };
  bool quaternion = true;
  bool have_header = false;
  pipeline::Samples out;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos ||
        line[line.find_first_not_of(" \t")] == '#') {
      continue;
    }
    std::vector<Field> f = split(line);
    if (!have_header) {
      std::string h;
      for (const auto& x : f) h += (h.empty() ? "" : ",") + x.text;
      if (h == "t,x,y,z,qw,qx,qy,qz")
        quaternion = true;
      else if (h == "t,x,y,z,rx,ry,rz")
        quaternion = false;
      else
        fail(1, "header must be t,x,y,z,qw,qx,qy,qz or t,x,y,z,rx,ry,rz (got \"" + h + "\")");
      have_header = true;
      continue;
    }
    const std::size_t want = quaternion ? 8 : 7;
    if (f.size() != want) {
      fail(1, "expected " + std::to_string(want) + " columns, got " + std::to_string(f.size()));
    }
    std::vector<double> v;
    for (const auto& x : f) {
      errno = 0;
      char* end = nullptr;
      const double d = std::strtod(x.text.c_str(), &end);
      if (x.text.empty() || end != x.text.c_str() + x.text.size() || errno == ERANGE ||
          !std::isfinite(d)) {
        fail(x.column, "not a finite number: \"" + x.text + "\"");
      }
      v.push_back(d);
    }
    pipeline::Sample s;
    s.t = v[0];
    s.p = {v[1], v[2], v[3]};
    if (quaternion) {
      Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
      if (std::abs(q.norm() - 1.0) > 1e-3) fail(f[4].column, "quaternion is not unit length");
      s.q = q.normalized();
    } else {
      const Eigen::Vector3d r(v[4], v[5], v[6]);
      const double a = r.norm();
      s.q = a > 0.0 ? Eigen::Quaterniond(Eigen::AngleAxisd(a, r / a))
                    : Eigen::Quaterniond::Identity();
    }
    if (!out.empty() && !(s.t > out.back().t)) fail(f[0].column, "t must increase strictly");
    out.push_back(s);
  }
  if (!have_header) {
    lineno = 1;
    fail(1, "empty file (no header)");
  }
  return out;
}

pipeline::Samples read_pose_csv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_pose_csv(ss.str(), path.string());
}

std::string format_pose_csv(const pipeline::Samples& samples) {
  std::string out = "t,x,y,z,qw,qx,qy,qz\n";
  for (const auto& s : samples) {
    const Eigen::Quaterniond q = s.q.normalized();
    for (double d : {s.t, s.p.x(), s.p.y(), s.p.z(), q.w(), q.x(), q.y()}) {
      out += format_double(d);
      out += ',';
    }
    out += format_double(q.z());
    out += '\n';
  }
  return out;
}

void write_pose_csv(const std::filesystem::path& path, const pipeline::Samples& samples) {
  write_file_atomic(path, format_pose_csv(samples));
}

}  // namespace wandrec::tracker
