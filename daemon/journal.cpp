// SPDX-License-Identifier: MIT
#include "daemon/journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "common/atomic_file.hpp"
#include "common/input_error.hpp"
#include "common/number_format.hpp"
#include "daemon/crc32.hpp"

namespace wandrec::daemon {
namespace {
constexpr const char* kMagic = "wandrec-journal";

std::runtime_error sys_error(const std::filesystem::path& path, const char* what) {
  return std::runtime_error(path.string() + ": " + what + ": " + std::strerror(errno));
}

std::vector<std::string> split_spaces(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  std::string w;
  while (in >> w) out.push_back(w);
  return out;
}

bool parse_int(const std::string& s, std::int64_t& v) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}

bool parse_double(const std::string& s, double& v) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size();
}
}  // namespace

std::string journal_record(const std::string& payload) {
  char crc[16];
  std::snprintf(crc, sizeof crc, "%08x", static_cast<unsigned>(crc32(payload)));
  return payload + " *" + crc + "\n";
}

JournalWriter::JournalWriter(const std::filesystem::path& path, const std::string& session_id,
                             std::int64_t start_ns)
    : path_(path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_APPEND | O_CLOEXEC, 0640);
  if (fd_ < 0) throw sys_error(path, "cannot create journal");
  try {
    write_record(std::string(kMagic) + " 1 " + session_id + " " + std::to_string(start_ns));
    sync();
    fsync_directory(path.parent_path());
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

JournalWriter::~JournalWriter() {
  try {
    close();
  } catch (...) {
    // close() already reported nothing we could act on here.
  }
}

void JournalWriter::write_record(const std::string& payload) {
  if (fd_ < 0) throw std::runtime_error(path_.string() + ": journal is closed");
  // After a partial record that could not be cut off, start on a new line
  // so that the reader loses only that one.
  const std::string rec = (torn_ ? "\n" : "") + journal_record(payload);
  std::size_t done = 0;
  while (done < rec.size()) {
    const ssize_t n = ::write(fd_, rec.data() + done, rec.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ++failed_;
      // A short write (disk full) left part of the record: cut it off, so
      // that the next record follows the last complete one.
      if (done > 0 || torn_) torn_ = ::ftruncate(fd_, static_cast<off_t>(size_)) != 0;
      errno = err;
      throw sys_error(path_, "journal write failed");
    }
    done += static_cast<std::size_t>(n);
  }
  size_ += rec.size();
  torn_ = false;
  dirty_ = true;
  ++records_;
}

void JournalWriter::append(const JournalSample& s) {
  std::string p = "S " + std::to_string(s.ts_ns);
  for (int i = 0; i < 3; ++i) p += " " + format_double(s.p[i]);
  p += " " + format_double(s.q.w()) + " " + format_double(s.q.x()) + " " + format_double(s.q.y()) +
       " " + format_double(s.q.z());
  try {
    // Samples refused earlier (disk full) are noted before the next one
    // that fits, so that the count survives a crash of the writer.
    if (refused_samples_ > noted_refused_) {
      write_record("L " + std::to_string(refused_samples_));
      noted_refused_ = refused_samples_;
    }
    write_record(p);
  } catch (const std::exception&) {
    ++refused_samples_;
    throw;
  }
}

void JournalWriter::append(const JournalMark& m) {
  write_record("M " + std::to_string(m.ts_ns) + (m.open ? " open" : " close"));
}

void JournalWriter::append(const JournalEnd& e) {
  write_record("E " + std::to_string(e.ts_ns) + " " + (e.reason.empty() ? "stop" : e.reason));
}

void JournalWriter::sync() {
  if (fd_ < 0 || !dirty_) return;
  if (::fdatasync(fd_) != 0) throw sys_error(path_, "journal fdatasync failed");
  dirty_ = false;
}

void JournalWriter::close() {
  if (fd_ < 0) return;
  const int fd = fd_;
  const bool ok = ::fsync(fd) == 0;
  fd_ = -1;
  ::close(fd);
  if (!ok) throw sys_error(path_, "journal fsync failed");
}

namespace {
// The payload of one line when its checksum matches, else nullopt.
std::optional<std::string> checked_payload(const std::string& line) {
  const std::size_t star = line.rfind(" *");
  if (star == std::string::npos || line.size() != star + 10) return std::nullopt;
  std::uint32_t want = 0;
  auto [p, ec] = std::from_chars(line.data() + star + 2, line.data() + line.size(), want, 16);
  if (ec != std::errc() || p != line.data() + line.size()) return std::nullopt;
  std::string payload = line.substr(0, star);
  if (crc32(payload) != want) return std::nullopt;
  return payload;
}

bool read_header(const std::vector<std::string>& w, JournalContents& c) {
  if (w.size() != 4 || w[0] != kMagic || w[1] != "1" || !parse_int(w[3], c.start_ns)) return false;
  c.session_id = w[2];
  return true;
}

// One S, M, L or E record into `c`; false when it is malformed.
bool read_body_record(const std::vector<std::string>& w, JournalContents& c) {
  if (w.empty()) return false;
  if (w[0] == "S" && w.size() == 9) {
    JournalSample s;
    double v[7];
    bool good = parse_int(w[1], s.ts_ns);
    for (int i = 0; good && i < 7; ++i) good = parse_double(w[2 + i], v[i]);
    if (!good) return false;
    s.p = Eigen::Vector3d(v[0], v[1], v[2]);
    s.q = Eigen::Quaterniond(v[3], v[4], v[5], v[6]);
    c.samples.push_back(s);
    return true;
  }
  if (w[0] == "M" && w.size() == 3) {
    JournalMark m;
    if (!parse_int(w[1], m.ts_ns) || (w[2] != "open" && w[2] != "close")) return false;
    m.open = w[2] == "open";
    c.marks.push_back(m);
    return true;
  }
  if (w[0] == "L" && w.size() == 2) {
    std::int64_t n = 0;
    if (!parse_int(w[1], n) || n < 1) return false;
    c.refused_samples = std::max(c.refused_samples, static_cast<std::size_t>(n));
    return true;
  }
  if (w[0] == "E" && w.size() == 3) {
    JournalEnd e;
    if (!parse_int(w[1], e.ts_ns)) return false;
    e.reason = w[2];
    c.end = e;
    return true;
  }
  return false;
}

std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open journal");
  std::ostringstream buf;
  buf << in.rdbuf();
  return buf.str();
}
}  // namespace

namespace {
// The first position in `line` (after 0) where a valid body record starts:
// a record glued to a torn one (written without a newline between them).
std::size_t find_glued_record(const std::string& line) {
  for (std::size_t p = 1; p + 10 < line.size(); ++p) {
    const char c = line[p];
    if ((c != 'S' && c != 'M' && c != 'E' && c != 'L') || line[p + 1] != ' ') continue;
    const std::optional<std::string> payload = checked_payload(line.substr(p));
    JournalContents probe;
    if (payload && read_body_record(split_spaces(*payload), probe)) return p;
  }
  return std::string::npos;
}
}  // namespace

JournalContents read_journal(const std::filesystem::path& path) {
  const std::string data = read_all(path);
  JournalContents c;
  c.total_bytes = data.size();
  std::size_t pos = 0;
  std::size_t kept = 0;
  std::size_t line_no = 1;  // of the line being read
  bool intact = true;
  auto bad = [&](std::size_t at, const std::string& why) {
    ++c.skipped_records;
    if (intact) {
      intact = false;
      c.good_bytes = at;
      c.tail_error =
          InputError(path.string(), line_no, 0, "byte " + std::to_string(at) + ": " + why).what();
    }
  };
  auto keep = [&](const std::string& payload, std::size_t at) {
    const auto w = split_spaces(payload);
    if (kept == 0) {
      if (!read_header(w, c)) {
        throw InputError(path.string(), line_no, 0, "not a wandrec journal (bad header)");
      }
    } else if (!read_body_record(w, c)) {
      bad(at, "malformed record \"" + payload.substr(0, 40) + "\"");
      return;
    }
    ++kept;
  };
  while (pos < data.size()) {
    const std::size_t nl = data.find('\n', pos);
    if (nl == std::string::npos) {
      bad(pos, "incomplete record (no end of line)");
      break;
    }
    const std::string line = data.substr(pos, nl - pos);
    if (const std::optional<std::string> payload = checked_payload(line)) {
      keep(*payload, pos);
    } else if (kept == 0) {
      break;  // no intact header: nothing here can be trusted
    } else {
      // Resynchronise: each record has its own checksum, so one bad record
      // costs only itself; a good one glued to it is still found.
      bad(pos, "bad checksum");
      const std::size_t glued = find_glued_record(line);
      if (glued != std::string::npos) {
        keep(*checked_payload(line.substr(glued)), pos + glued);
      }
    }
    ++line_no;
    pos = nl + 1;
    if (intact) c.good_bytes = pos;
  }
  if (kept == 0) {
    throw InputError(path.string(), 1, 0, "not a wandrec journal (no intact header)");
  }
  if (!intact) {
    c.tail_error += "; skipped " + std::to_string(c.skipped_records) + " bad record" +
                    (c.skipped_records == 1 ? "" : "s") + ", kept " + std::to_string(kept) +
                    " records";
  }
  return c;
}

}  // namespace wandrec::daemon
