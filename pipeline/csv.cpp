// SPDX-License-Identifier: MIT
#include "pipeline/csv.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/number_format.hpp"
#include "pipeline/orientation.hpp"

namespace wandrec::pipeline {
namespace {

struct Field {
  std::string_view text;
  std::size_t column = 1;  // 1-based character column of the field's first character
};

std::vector<Field> split(std::string_view line) {
  std::vector<Field> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string_view f =
        line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
    std::size_t lead = 0;
    while (lead < f.size() && (f[lead] == ' ' || f[lead] == '\t')) ++lead;
    std::size_t end = f.size();
    while (end > lead && (f[end - 1] == ' ' || f[end - 1] == '\t')) --end;
    out.push_back({f.substr(lead, end - lead), start + lead + 1});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

[[noreturn]] void fail(const std::string& source, std::size_t line, std::size_t col,
                       const std::string& msg) {
  throw CsvError(source + ":" + std::to_string(line) + ":" + std::to_string(col) + ": " + msg);
}

enum Col { T, X, Y, Z, QW, QX, QY, QZ, RX, RY, RZ, kCols };
constexpr std::array<const char*, kCols> kNames = {"t",  "x",  "y",  "z",  "qw", "qx",
                                                   "qy", "qz", "rx", "ry", "rz"};

void append_row(std::string& out, const Sample& s, const CsvWriteOptions& opt) {
  auto add = [&](double v) {
    out += ',';
    out += format_double(v);
  };
  out += format_double(s.t);
  add(s.p.x());
  add(s.p.y());
  add(s.p.z());
  const Eigen::Quaterniond q = s.q.normalized();
  if (opt.quaternion) {
    add(q.w());
    add(q.x());
    add(q.y());
    add(q.z());
  }
  if (opt.euler) {
    const Eigen::Vector3d e = euler_from_quaternion(q);
    add(e.x());
    add(e.y());
    add(e.z());
  }
  if (opt.velocity) {
    add(s.v.x());
    add(s.v.y());
    add(s.v.z());
  }
  out += '\n';
}

std::string header(const CsvWriteOptions& opt) {
  std::string h = "t,x,y,z";
  if (opt.quaternion) h += ",qw,qx,qy,qz";
  if (opt.euler) h += ",rx,ry,rz";
  if (opt.velocity) h += ",vx,vy,vz";
  return h;
}

}  // namespace

Samples parse_samples_csv(std::string_view text, const std::string& source) {
  std::array<std::optional<std::size_t>, kCols> idx{};
  std::size_t nfields = 0;
  bool have_header = false;
  bool use_quat = false, use_euler = false;
  Samples out;
  std::size_t lineno = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#') continue;
    const std::vector<Field> fields = split(line);
    if (!have_header) {
      have_header = true;
      nfields = fields.size();
      for (std::size_t i = 0; i < fields.size(); ++i) {
        for (int c = 0; c < kCols; ++c) {
          if (fields[i].text == kNames[c]) {
            if (idx[c]) {
              fail(source, lineno, fields[i].column,
                   "column '" + std::string(kNames[c]) + "' appears twice");
            }
            idx[c] = i;
          }
        }
      }
      for (int c : {T, X, Y, Z}) {
        if (!idx[c]) {
          fail(source, lineno, 1,
               "header lacks required column '" + std::string(kNames[c]) +
                   "' (need t,x,y,z; optional qw,qx,qy,qz or rx,ry,rz)");
        }
      }
      const int nq = !!idx[QW] + !!idx[QX] + !!idx[QY] + !!idx[QZ];
      const int ne = !!idx[RX] + !!idx[RY] + !!idx[RZ];
      if (nq != 0 && nq != 4) fail(source, lineno, 1, "quaternion needs all of qw,qx,qy,qz");
      if (ne != 0 && ne != 3 && nq != 4)
        fail(source, lineno, 1, "Euler angles need all of rx,ry,rz");
      use_quat = nq == 4;
      use_euler = !use_quat && ne == 3;
      continue;
    }
    if (fields.size() != nfields) {
      fail(source, lineno, fields.size() < nfields ? line.size() + 1 : fields[nfields].column,
           "expected " + std::to_string(nfields) + " fields as in the header, got " +
               std::to_string(fields.size()));
    }
    auto num = [&](int c) {
      const Field& f = fields[*idx[c]];
      double v = 0.0;
      const char* b = f.text.data();
      const char* e = b + f.text.size();
      if (!f.text.empty() && *b == '+') ++b;
      auto [ptr, ec] = std::from_chars(b, e, v);
      if (f.text.empty() || ec != std::errc() || ptr != e || !std::isfinite(v)) {
        fail(source, lineno, f.column,
             "column '" + std::string(kNames[c]) + "': expected a finite number, got '" +
                 std::string(f.text) + "'");
      }
      return v;
    };
    Sample s;
    s.t = num(T);
    s.p = {num(X), num(Y), num(Z)};
    if (!out.empty() && !(s.t > out.back().t)) {
      fail(source, lineno, fields[*idx[T]].column,
           "time " + std::string(fields[*idx[T]].text) + " does not increase (previous " +
               format_double(out.back().t) + ")");
    }
    if (use_quat) {
      Eigen::Quaterniond q(num(QW), num(QX), num(QY), num(QZ));
      const double n = q.norm();
      if (std::abs(n - 1.0) > 1e-3) {
        fail(source, lineno, fields[*idx[QW]].column,
             "quaternion is not of unit length (norm " + format_double(n) + ")");
      }
      s.q = q.normalized();
    } else if (use_euler) {
      s.q = quaternion_from_euler({num(RX), num(RY), num(RZ)});
    }
    out.push_back(s);
  }
  if (!have_header) fail(source, lineno == 0 ? 1 : lineno, 1, "empty file: expected a header line");
  if (out.empty()) fail(source, lineno, 1, "no samples after the header");
  return out;
}

Samples read_samples_csv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CsvError(path.string() + ": cannot open for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw CsvError(path.string() + ": read error");
  return parse_samples_csv(ss.str(), path.string());
}

std::string format_samples_csv(const Samples& samples, const CsvWriteOptions& opt) {
  std::string out = header(opt) + "\n";
  for (const Sample& s : samples) append_row(out, s, opt);
  return out;
}

void write_samples_csv(const std::filesystem::path& path, const Samples& samples,
                       const CsvWriteOptions& opt) {
  write_file_atomic(path, format_samples_csv(samples, opt));
}

std::string format_keyframes_csv(const Keyframes& keyframes, const CsvWriteOptions& opt) {
  std::string out = "index,reason," + header(opt) + "\n";
  for (const Keyframe& k : keyframes) {
    out += std::to_string(k.index);
    out += ',';
    out += to_string(k.reason);
    out += ',';
    append_row(out, k.s, opt);
  }
  return out;
}

void write_keyframes_csv(const std::filesystem::path& path, const Keyframes& keyframes,
                         const CsvWriteOptions& opt) {
  write_file_atomic(path, format_keyframes_csv(keyframes, opt));
}

}  // namespace wandrec::pipeline
