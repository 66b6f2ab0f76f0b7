// SPDX-License-Identifier: MIT
#include "daemon/net/file_store.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "common/atomic_file.hpp"

namespace wandrec::net {
namespace fs = std::filesystem;

FileStore::FileStore(fs::path dir, Validator validator)
    : dir_(std::move(dir)), validator_(std::move(validator)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw std::runtime_error("cannot create receive directory " + dir_.string() + ": " +
                             ec.message());
}

fs::path FileStore::path_of(const std::string& session_id, const std::string& name) const {
  return dir_ / session_id / name;
}

std::variant<Ack, ErrorReply> FileStore::put(const Upload& u) {
  auto error = [&](ErrorCode code, std::string message) {
    return ErrorReply{code, kNoOffset, u.session_id, u.name, std::move(message)};
  };
  if (auto why = check_session_id(u.session_id)) {
    auto e = error(ErrorCode::BadSessionId, "session id " + *why);
    e.session_id.clear();
    e.name.clear();
    return e;
  }
  if (auto why = check_file_name(u.name)) {
    auto e = error(ErrorCode::BadName, "file name " + *why);
    e.name.clear();
    return e;
  }
  const Sha256 actual = sha256(u.payload);
  if (actual != u.sha256)
    return error(ErrorCode::HashMismatch,
                 "SHA-256 " + to_hex(u.sha256) + " does not match the payload's " + to_hex(actual));

  std::lock_guard lock(mutex_);
  const fs::path session_dir = dir_ / u.session_id;
  const fs::path target = session_dir / u.name;
  std::error_code ec;
  if (fs::exists(target, ec)) {
    std::ifstream in(target, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    if (!in && !in.eof())
      return error(ErrorCode::StorageFailed, "cannot read stored " + target.string());
    const Sha256 stored = sha256(ss.str());
    if (stored == u.sha256) return Ack{u.session_id, u.name, stored, AckStatus::AlreadyStored};
    return error(ErrorCode::Conflict, u.session_id + "/" + u.name +
                                          " is already stored with different content (sha256 " +
                                          to_hex(stored) + "); files are never overwritten");
  }
  if (validator_) {
    std::optional<std::string> why;
    try {
      why = validator_(u.name, u.payload);
    } catch (const std::exception& e) {
      why = std::string("validator failed: ") + e.what();
    }
    if (why) return error(ErrorCode::ValidationFailed, *why);
  }
  try {
    const bool fresh_dir = !fs::exists(session_dir, ec);
    fs::create_directories(session_dir, ec);
    if (ec) throw std::runtime_error("cannot create " + session_dir.string() + ": " + ec.message());
    if (fresh_dir) fsync_directory(dir_);
    write_file_atomic(target, u.payload);
  } catch (const std::exception& e) {
    return error(ErrorCode::StorageFailed, e.what());
  }
  return Ack{u.session_id, u.name, actual, AckStatus::Stored};
}

}  // namespace wandrec::net
