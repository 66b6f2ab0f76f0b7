// SPDX-License-Identifier: MIT
#include "daemon/net/outbox.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "common/atomic_file.hpp"
#include "daemon/net/protocol.hpp"

namespace wandrec::net {
namespace fs = std::filesystem;
namespace {

constexpr std::size_t kSeqDigits = 16;
constexpr std::string_view kJobMagic = "wandrec-outbox 1 sha256 ";
constexpr std::size_t kJobHeader = kJobMagic.size() + 64 + 1;

std::string job_header(std::string_view content) {
  return std::string(kJobMagic) + to_hex(sha256(content)) + "\n";
}

std::string job_file_name(std::uint64_t seq, const std::string& sid, const std::string& name) {
  char buf[kSeqDigits + 1];
  std::snprintf(buf, sizeof buf, "%016llu", static_cast<unsigned long long>(seq));
  return std::string(buf) + "+" + sid + "+" + name;
}

// Parses "<16 digits>+<sid>+<name>"; false for anything else.
bool parse_job_file_name(const std::string& file, Job& job) {
  if (file.size() < kSeqDigits + 4 || file[kSeqDigits] != '+') return false;
  std::uint64_t seq = 0;
  for (std::size_t i = 0; i < kSeqDigits; ++i) {
    if (file[i] < '0' || file[i] > '9') return false;
    seq = seq * 10 + static_cast<std::uint64_t>(file[i] - '0');
  }
  const auto rest = file.substr(kSeqDigits + 1);
  const auto plus = rest.find('+');
  if (plus == std::string::npos) return false;
  job.seq = seq;
  job.session_id = rest.substr(0, plus);
  job.name = rest.substr(plus + 1);
  return !check_session_id(job.session_id) && !check_file_name(job.name);
}

// Whether a job file's first bytes are no header at all, rather than a
// damaged one: more than kMaxHeaderDamage of the magic's bytes differ.
constexpr std::size_t kMaxHeaderDamage = 3;
bool lacks_header(std::string_view file) {
  std::size_t differ = 0;
  for (std::size_t i = 0; i < kJobMagic.size(); ++i)
    differ += i >= file.size() || file[i] != kJobMagic[i];
  return differ > kMaxHeaderDamage;
}

std::string read_whole(const fs::path& path, bool& ok) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  ok = in.good() || in.eof();
  return ss.str();
}

void make_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error("cannot create outbox directory " + dir.string() + ": " +
                             ec.message());
}

}  // namespace

Outbox::Outbox(fs::path dir) : dir_(std::move(dir)) {
  make_dir(dir_);
  make_dir(dir_ / "failed");
  for (const auto& d : {dir_, dir_ / "failed"}) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const auto n = e.path().filename().string();
      if (!n.empty() && n[0] == '.' && n.find(".tmp-") != std::string::npos)
        fs::remove(e.path(), ec);
    }
  }
  for (const auto& j : scan(dir_)) {
    next_seq_ = std::max(next_seq_, j.seq + 1);
    add_header_if_missing(j);
  }
  for (const auto& j : scan(dir_ / "failed")) next_seq_ = std::max(next_seq_, j.seq + 1);
}

void Outbox::add_header_if_missing(const Job& job) {
  bool ok = false;
  const std::string file = read_whole(job.path, ok);
  if (!ok || !lacks_header(file)) return;
  write_file_atomic(job.path, job_header(file) + file);
  spdlog::warn("outbox: {} had no stored SHA-256 (written without one); hashed now, {} bytes",
               job.path.string(), file.size());
}

std::vector<Job> Outbox::scan(const fs::path& dir) const {
  std::vector<Job> jobs;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw std::runtime_error("cannot list outbox " + dir.string() + ": " + ec.message());
  for (const auto& e : it) {
    Job j;
    if (!e.is_regular_file(ec) || !parse_job_file_name(e.path().filename().string(), j)) continue;
    j.path = e.path();
    const auto bytes = static_cast<std::uint64_t>(e.file_size(ec));
    if (ec) continue;  // vanished meanwhile
    j.size = bytes > kJobHeader ? bytes - kJobHeader : 0;
    jobs.push_back(std::move(j));
  }
  std::sort(jobs.begin(), jobs.end(), [](const Job& a, const Job& b) { return a.seq < b.seq; });
  return jobs;
}

Job Outbox::enqueue(const std::string& session_id, const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + file.string() + " for the outbox");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read " + file.string() + " for the outbox");
  return enqueue_content(session_id, file.filename().string(), ss.str());
}

Job Outbox::enqueue_content(const std::string& session_id, const std::string& name,
                            std::string_view content) {
  if (auto why = check_session_id(session_id))
    throw std::invalid_argument("outbox: session id " + *why);
  if (auto why = check_file_name(name)) throw std::invalid_argument("outbox: file name " + *why);
  std::lock_guard lock(mutex_);
  const auto old = scan(dir_);
  Job j;
  j.seq = next_seq_++;
  j.session_id = session_id;
  j.name = name;
  j.path = dir_ / job_file_name(j.seq, session_id, name);
  j.size = content.size();
  std::string file = job_header(content);
  file.append(content);
  write_file_atomic(j.path, file);
  // Only now drop an older job for the same file: a crash in between leaves
  // both, and the resend of the older one is harmless or a reported conflict.
  bool removed = false;
  for (const auto& o : old) {
    if (o.session_id == session_id && o.name == name) {
      std::error_code ec;
      fs::remove(o.path, ec);
      removed = true;
    }
  }
  if (removed) fsync_directory(dir_);
  return j;
}

std::vector<Job> Outbox::pending() const {
  std::lock_guard lock(mutex_);
  return scan(dir_);
}

std::size_t Outbox::pending_count() const {
  return pending().size();
}

void Outbox::complete(const Job& job) {
  std::lock_guard lock(mutex_);
  std::error_code ec;
  if (fs::remove(job.path, ec)) fsync_directory(dir_);
  if (ec)
    throw std::runtime_error("cannot remove outbox job " + job.path.string() + ": " + ec.message());
}

void Outbox::fail(const Job& job, const std::string& reason) {
  std::lock_guard lock(mutex_);
  const auto target = dir_ / "failed" / job.path.filename();
  write_file_atomic(reason_path(job), reason + "\n");
  std::error_code ec;
  fs::rename(job.path, target, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    throw std::runtime_error("cannot move outbox job " + job.path.string() +
                             " to failed/: " + ec.message());
  fsync_directory(dir_ / "failed");
  fsync_directory(dir_);
}

fs::path Outbox::reason_path(const Job& job) const {
  return dir_ / "failed" / ("reason+" + job.path.filename().string());
}

std::string Outbox::failed_reason(const Job& job) const {
  std::ifstream in(reason_path(job));
  std::string line;
  std::getline(in, line);
  return line.empty() ? "moved to outbox/failed/ (no reason kept)" : line;
}

std::vector<Job> Outbox::failed() const {
  std::lock_guard lock(mutex_);
  return scan(dir_ / "failed");
}

std::string Outbox::read(const Job& job) {
  std::ifstream in(job.path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open outbox job " + job.path.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read outbox job " + job.path.string());
  std::string file = ss.str();
  if (file.size() < kJobHeader || file.compare(0, kJobMagic.size(), kJobMagic) != 0 ||
      file[kJobHeader - 1] != '\n')
    throw CorruptJob("outbox job " + job.path.string() + " has no valid header");
  const std::string stored = file.substr(kJobMagic.size(), 64);
  file.erase(0, kJobHeader);
  const std::string actual = to_hex(sha256(file));
  if (actual != stored)
    throw CorruptJob("outbox job " + job.path.string() + " is corrupt: its content hashes to " +
                     actual + ", the SHA-256 taken at enqueue is " + stored);
  return file;
}

}  // namespace wandrec::net
