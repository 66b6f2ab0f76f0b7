// SPDX-License-Identifier: MIT
#pragma once
// The receiver's storage: files under DIR/<client>/<session id>/<file name>,
// where <client> is the name in the client's certificate, so a client can
// write only below its own directory. A payload is received into a
// temporary file in DIR/.incoming/ (hashed as it is written, never held in
// memory whole) and renamed into place once complete, hashed and validated,
// so a reader or a power cut sees the whole file or none. Leftovers in
// DIR/.incoming/ (a killed receiver) are deleted on construction.
//
// Idempotent by client + session id + name: storing identical content again
// reports AlreadyStored and writes nothing; different content for a stored
// name is a Conflict (never overwritten). Symbolic links below DIR are never
// followed (a link where a directory or file belongs is a StorageFailed
// error). Files and directories are created with modes 0666 / 0777 less the
// umask (0640 / 0750 under UMask=0027).
//
// Thread-safe (an internal mutex serialises commits). One FileStore per DIR.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

#include "daemon/net/protocol.hpp"

namespace wandrec::net {

// Returns an error message to reject the file, std::nullopt to accept it.
using Validator =
    std::function<std::optional<std::string>(const std::string& name, std::string_view content)>;

class FileStore {
 public:
  // A payload on its way into the store: a temporary file, removed on
  // destruction unless committed.
  class Incoming {
   public:
    ~Incoming();
    Incoming(const Incoming&) = delete;
    Incoming& operator=(const Incoming&) = delete;
    // Appends `bytes`. After an I/O error (disk full) further writes are
    // ignored and commit() reports StorageFailed.
    void write(std::string_view bytes);
    // SHA-256 of everything written (once; ends the writing).
    const Sha256& digest();
    std::uint64_t size() const { return size_; }

   private:
    friend class FileStore;
    Incoming(int dir_fd, std::string tmp_name, int fd, std::string client, std::string session_id,
             std::string name);
    int dir_fd_;
    std::string tmp_name_;
    int fd_;
    std::string client_, session_id_, name_;
    std::uint64_t size_ = 0;
    std::string error_;
    Sha256Hasher hasher_;
    std::optional<Sha256> digest_;
    bool committed_ = false;
  };

  // Creates `dir` and DIR/.incoming/ if missing and empties DIR/.incoming/.
  // Throws std::runtime_error naming the path.
  FileStore(std::filesystem::path dir, Validator validator = {});
  ~FileStore();
  FileStore(const FileStore&) = delete;
  FileStore& operator=(const FileStore&) = delete;

  // Checks the names (the store never trusts its caller) and opens a
  // temporary file. Never throws for bad input or I/O errors.
  std::variant<std::unique_ptr<Incoming>, ErrorReply> begin(const std::string& client,
                                                            const std::string& session_id,
                                                            const std::string& name);
  // Compares the payload's hash with `claimed` (HashMismatch) and with a
  // stored file, runs the validator on a new file, renames it into place.
  std::variant<Ack, ErrorReply> commit(Incoming& incoming, const Sha256& claimed);
  // begin + write + commit of a whole upload.
  std::variant<Ack, ErrorReply> put(const std::string& client, const Upload& upload);

  std::filesystem::path path_of(const std::string& client, const std::string& session_id,
                                const std::string& name) const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  Validator validator_;
  int root_fd_ = -1;
  int incoming_fd_ = -1;
  std::uint64_t counter_ = 0;
  std::mutex mutex_;
};

}  // namespace wandrec::net
