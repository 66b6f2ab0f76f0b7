// SPDX-License-Identifier: MIT
#include "pipeline/io/csv.hpp"

#include <array>
#include <cmath>
#include <optional>

#include "common/atomic_file.hpp"
#include "common/csv_reader.hpp"
#include "common/number_format.hpp"
#include "pipeline/orientation.hpp"

namespace wandrec::pipeline {
namespace {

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

// The rows as samples (`t` as written), and their times as exact
// nanoseconds.
Samples samples_from_table(const CsvTable& csv, std::vector<std::int64_t>& times_ns) {
  std::array<std::optional<std::size_t>, kCols> idx{};
  for (int c = 0; c < kCols; ++c) idx[c] = csv.find(kNames[c]);
  for (int c : {T, X, Y, Z}) {
    csv.require(kNames[c], "(need t,x,y,z; optional qw,qx,qy,qz or rx,ry,rz)");
  }
  const std::size_t header_line = csv.header().line;
  const int nq = !!idx[QW] + !!idx[QX] + !!idx[QY] + !!idx[QZ];
  const int ne = !!idx[RX] + !!idx[RY] + !!idx[RZ];
  if (nq != 0 && nq != 4) csv.fail_at(header_line, 1, "quaternion needs all of qw,qx,qy,qz");
  if (ne != 0 && ne != 3 && nq != 4)
    csv.fail_at(header_line, 1, "Euler angles need all of rx,ry,rz");
  const bool use_quat = nq == 4;
  const bool use_euler = !use_quat && ne == 3;
  Samples out;
  out.reserve(csv.rows().size());
  times_ns.clear();
  times_ns.reserve(csv.rows().size());
  for (const CsvRow& row : csv.rows()) {
    auto num = [&](int c) { return csv.number(row, *idx[c]); };
    Sample s;
    s.t = num(T);
    const std::string& t_text = csv.text(row, *idx[T]);
    const std::optional<std::int64_t> t_ns = parse_seconds_ns(t_text);
    if (!t_ns) csv.fail(row, *idx[T], "time " + csv_echo(t_text) + " is beyond +-9.2e9 s");
    s.p = {num(X), num(Y), num(Z)};
    std::int64_t since_first = 0;
    if (!times_ns.empty() && __builtin_sub_overflow(*t_ns, times_ns.front(), &since_first)) {
      csv.fail(row, *idx[T], "time " + csv_echo(t_text) + " is too far from the first sample's");
    }
    if (!times_ns.empty() && !(*t_ns > times_ns.back())) {
      csv.fail_at(row.line, row.fields[*idx[T]].column,
                  "time " + csv_echo(t_text) + " does not increase (previous " +
                      csv_echo(csv.text(csv.rows()[times_ns.size() - 1], *idx[T])) + ")");
    }
    times_ns.push_back(*t_ns);
    if (use_quat) {
      Eigen::Quaterniond q(num(QW), num(QX), num(QY), num(QZ));
      const double n = q.norm();
      if (std::abs(n - 1.0) > 1e-3) {
        csv.fail_at(row.line, row.fields[*idx[QW]].column,
                    "quaternion is not of unit length (norm " + describe_double(n) + ")");
      }
      s.q = q.normalized();
    } else if (use_euler) {
      s.q = quaternion_from_euler({num(RX), num(RY), num(RZ)});
    }
    out.push_back(s);
  }
  if (out.empty()) csv.fail_at(header_line, 1, "no samples after the header");
  return out;
}

Samples as_read(const CsvTable& csv) {
  std::vector<std::int64_t> ns;
  return samples_from_table(csv, ns);
}

Recording as_recording(const CsvTable& csv) {
  std::vector<std::int64_t> ns;
  Recording r{samples_from_table(csv, ns), 0};
  r.start_ns = ns.front();
  for (std::size_t i = 0; i < ns.size(); ++i) r.samples[i].t = seconds_between(r.start_ns, ns[i]);
  return r;
}

}  // namespace

Samples parse_samples_csv(std::string_view text, const std::string& source) {
  return as_read(CsvTable::parse(text, source));
}

Samples read_samples_csv(const std::filesystem::path& path) {
  return as_read(CsvTable::read(path));
}

Recording parse_recording_csv(std::string_view text, const std::string& source) {
  return as_recording(CsvTable::parse(text, source));
}

Recording read_recording_csv(const std::filesystem::path& path) {
  return as_recording(CsvTable::read(path));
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
  // The sample columns without the single velocity, then both velocities.
  CsvWriteOptions sample = opt;
  sample.velocity = false;
  std::string out = "index,reason," + header(sample);
  if (opt.velocity) out += ",vx_in,vy_in,vz_in,vx_out,vy_out,vz_out";
  out += '\n';
  for (const Keyframe& k : keyframes) {
    out += std::to_string(k.index);
    out += ',';
    out += to_string(k.reason);
    out += ',';
    append_row(out, k.s, sample);
    if (opt.velocity) {
      out.pop_back();  // the row's '\n'
      for (const Eigen::Vector3d* v : {&incoming_velocity(k), &k.s.v}) {
        for (int i = 0; i < 3; ++i) {
          out += ',';
          out += format_double((*v)[i]);
        }
      }
      out += '\n';
    }
  }
  return out;
}

void write_keyframes_csv(const std::filesystem::path& path, const Keyframes& keyframes,
                         const CsvWriteOptions& opt) {
  write_file_atomic(path, format_keyframes_csv(keyframes, opt));
}

}  // namespace wandrec::pipeline
