// SPDX-License-Identifier: MIT
#include "daemon/net/file_store.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <stdio.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace wandrec::net {
namespace fs = std::filesystem;
namespace {

constexpr const char* kIncoming = ".incoming";

std::string errno_text(int e) {
  return std::system_category().message(e);
}

// An owned file descriptor.
struct Fd {
  int fd = -1;
  Fd() = default;
  explicit Fd(int f) : fd(f) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Opens the directory `name` in `parent`, refusing a symbolic link; with
// `create`, makes it when missing (`created` tells). -1 and an empty
// `error` when it is missing and not to be created.
int open_dir(int parent, const std::string& name, bool create, bool& created, std::string& error) {
  created = create && ::mkdirat(parent, name.c_str(), 0777) == 0;
  if (create && !created && errno != EEXIST) {
    error = "cannot create directory " + name + ": " + errno_text(errno);
    return -1;
  }
  const int fd = ::openat(parent, name.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOENT && !create) return -1;
    error = name + (e == ELOOP || e == ENOTDIR
                        ? std::string(" is not a directory (symbolic links are not followed)")
                        : ": " + errno_text(e));
  }
  return fd;
}

bool write_all(int fd, std::string_view bytes, std::string& error) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      error = errno_text(errno);
      return false;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

// SHA-256 of the file open at `fd`, read from its start.
std::optional<Sha256> hash_fd(int fd, std::string& error) {
  Sha256Hasher h;
  std::string buf(64 * 1024, '\0');
  off_t at = 0;
  for (;;) {
    const ssize_t n = ::pread(fd, buf.data(), buf.size(), at);
    if (n < 0) {
      if (errno == EINTR) continue;
      error = errno_text(errno);
      return std::nullopt;
    }
    if (n == 0) return h.finish();
    h.update(std::string_view(buf.data(), static_cast<std::size_t>(n)));
    at += n;
  }
}

// The file's content mapped read-only (page cache, not heap memory).
class Mapping {
 public:
  Mapping(int fd, std::uint64_t size) : size_(static_cast<std::size_t>(size)) {
    if (size_ == 0) return;
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p != MAP_FAILED) data_ = p;
  }
  ~Mapping() {
    if (data_) ::munmap(data_, size_);
  }
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  bool ok() const { return size_ == 0 || data_; }
  std::string_view view() const {
    return data_ ? std::string_view(static_cast<const char*>(data_), size_) : std::string_view();
  }

 private:
  std::size_t size_;
  void* data_ = nullptr;
};

}  // namespace

FileStore::Incoming::Incoming(int dir_fd, std::string tmp_name, int fd, std::string client,
                              std::string session_id, std::string name)
    : dir_fd_(dir_fd),
      tmp_name_(std::move(tmp_name)),
      fd_(fd),
      client_(std::move(client)),
      session_id_(std::move(session_id)),
      name_(std::move(name)) {}

FileStore::Incoming::~Incoming() {
  ::close(fd_);
  if (!committed_) ::unlinkat(dir_fd_, tmp_name_.c_str(), 0);
}

void FileStore::Incoming::write(std::string_view bytes) {
  if (digest_) return;
  hasher_.update(bytes);
  size_ += bytes.size();
  if (error_.empty() && !write_all(fd_, bytes, error_))
    error_ = "cannot write " + std::string(kIncoming) + "/" + tmp_name_ + ": " + error_;
}

const Sha256& FileStore::Incoming::digest() {
  if (!digest_) digest_ = hasher_.finish();
  return *digest_;
}

FileStore::FileStore(fs::path dir, Validator validator)
    : dir_(std::move(dir)), validator_(std::move(validator)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw std::runtime_error("cannot create receive directory " + dir_.string() + ": " +
                             ec.message());
  root_fd_ = ::open(dir_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (root_fd_ < 0)
    throw std::runtime_error("cannot open receive directory " + dir_.string() + ": " +
                             errno_text(errno));
  bool created = false;
  std::string error;
  incoming_fd_ = open_dir(root_fd_, kIncoming, true, created, error);
  if (incoming_fd_ < 0) {
    ::close(root_fd_);
    throw std::runtime_error("receive directory " + dir_.string() + ": " + error);
  }
  // Leftovers of a receiver that was killed mid-upload.
  const int scan_fd = ::dup(incoming_fd_);
  if (DIR* d = scan_fd >= 0 ? ::fdopendir(scan_fd) : nullptr) {
    while (const dirent* e = ::readdir(d)) {
      if (std::strcmp(e->d_name, ".") != 0 && std::strcmp(e->d_name, "..") != 0)
        ::unlinkat(incoming_fd_, e->d_name, 0);
    }
    ::closedir(d);
  } else if (scan_fd >= 0) {
    ::close(scan_fd);
  }
}

FileStore::~FileStore() {
  ::close(incoming_fd_);
  ::close(root_fd_);
}

fs::path FileStore::path_of(const std::string& client, const std::string& session_id,
                            const std::string& name) const {
  return dir_ / client / session_id / name;
}

std::variant<std::unique_ptr<FileStore::Incoming>, ErrorReply> FileStore::begin(
    const std::string& client, const std::string& session_id, const std::string& name) {
  auto error = [&](ErrorCode code, std::string message) {
    return ErrorReply{code, kNoOffset, session_id, name, std::move(message)};
  };
  if (auto why = check_session_id(session_id)) {
    auto e = error(ErrorCode::BadSessionId, "session id " + *why);
    e.session_id.clear();
    e.name.clear();
    return e;
  }
  if (auto why = check_file_name(name)) {
    auto e = error(ErrorCode::BadName, "file name " + *why);
    e.name.clear();
    return e;
  }
  if (auto why = check_name(client, kMaxSessionIdLength))
    return error(ErrorCode::StorageFailed, "client name " + *why);
  std::string tmp;
  {
    std::lock_guard lock(mutex_);
    tmp = std::to_string(::getpid()) + "-" + std::to_string(counter_++);
  }
  const int fd =
      ::openat(incoming_fd_, tmp.c_str(), O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0)
    return error(ErrorCode::StorageFailed, "cannot create a temporary file in " +
                                               (dir_ / kIncoming).string() + ": " +
                                               errno_text(errno));
  return std::unique_ptr<Incoming>(
      new Incoming(incoming_fd_, std::move(tmp), fd, client, session_id, name));
}

std::variant<Ack, ErrorReply> FileStore::commit(Incoming& in, const Sha256& claimed) {
  auto error = [&](ErrorCode code, std::string message) {
    return ErrorReply{code, kNoOffset, in.session_id_, in.name_, std::move(message)};
  };
  const Sha256 actual = in.digest();
  if (actual != claimed)
    return error(ErrorCode::HashMismatch,
                 "SHA-256 " + to_hex(claimed) + " does not match the payload's " + to_hex(actual));
  if (!in.error_.empty()) return error(ErrorCode::StorageFailed, in.error_);

  std::lock_guard lock(mutex_);
  const std::string where = in.client_ + "/" + in.session_id_;
  const std::string target = where + "/" + in.name_;
  bool client_created = false, session_created = false;
  std::string why;
  Fd client_dir(open_dir(root_fd_, in.client_, false, client_created, why));
  if (!why.empty()) return error(ErrorCode::StorageFailed, why);
  Fd session_dir;
  if (client_dir.fd >= 0) {
    session_dir.fd = open_dir(client_dir.fd, in.session_id_, false, session_created, why);
    if (!why.empty()) return error(ErrorCode::StorageFailed, in.client_ + "/" + why);
  }
  if (session_dir.fd >= 0) {
    Fd stored(::openat(session_dir.fd, in.name_.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC));
    if (stored.fd >= 0) {
      auto h = hash_fd(stored.fd, why);
      if (!h) return error(ErrorCode::StorageFailed, "cannot read stored " + target + ": " + why);
      if (*h == actual) return Ack{in.session_id_, in.name_, actual, AckStatus::AlreadyStored};
      return error(ErrorCode::Conflict, in.session_id_ + "/" + in.name_ +
                                            " is already stored with different content (sha256 " +
                                            to_hex(*h) + "); files are never overwritten");
    }
    if (errno == ELOOP)
      return error(ErrorCode::StorageFailed,
                   target + " is a symbolic link (symbolic links are not followed)");
    if (errno != ENOENT)
      return error(ErrorCode::StorageFailed, "cannot open " + target + ": " + errno_text(errno));
  }
  if (validator_) {
    Mapping map(in.fd_, in.size_);
    if (!map.ok())
      return error(ErrorCode::StorageFailed,
                   "cannot map the received " + in.name_ + " to check it");
    std::optional<std::string> reason;
    try {
      reason = validator_(in.name_, map.view());
    } catch (const std::exception& e) {
      reason = std::string("validator failed: ") + e.what();
    }
    if (reason) return error(ErrorCode::ValidationFailed, *reason);
  }
  if (client_dir.fd < 0) {
    client_dir.fd = open_dir(root_fd_, in.client_, true, client_created, why);
    if (client_dir.fd < 0) return error(ErrorCode::StorageFailed, why);
  }
  if (session_dir.fd < 0) {
    session_dir.fd = open_dir(client_dir.fd, in.session_id_, true, session_created, why);
    if (session_dir.fd < 0) return error(ErrorCode::StorageFailed, in.client_ + "/" + why);
  }
  if (::fsync(in.fd_) != 0)
    return error(ErrorCode::StorageFailed,
                 "cannot sync the received " + in.name_ + ": " + errno_text(errno));
  if (::renameat2(incoming_fd_, in.tmp_name_.c_str(), session_dir.fd, in.name_.c_str(),
                  RENAME_NOREPLACE) != 0)
    return error(ErrorCode::StorageFailed,
                 "cannot move the received file to " + target + ": " + errno_text(errno));
  in.committed_ = true;
  ::fsync(session_dir.fd);
  if (session_created) ::fsync(client_dir.fd);
  if (client_created) ::fsync(root_fd_);
  return Ack{in.session_id_, in.name_, actual, AckStatus::Stored};
}

std::variant<Ack, ErrorReply> FileStore::put(const std::string& client, const Upload& u) {
  auto b = begin(client, u.session_id, u.name);
  if (auto* e = std::get_if<ErrorReply>(&b)) return std::move(*e);
  auto& in = *std::get<std::unique_ptr<Incoming>>(b);
  in.write(u.payload);
  return commit(in, u.sha256);
}

}  // namespace wandrec::net
