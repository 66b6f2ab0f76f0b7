// SPDX-License-Identifier: MIT
#pragma once
// The receiver's storage: files under DIR/<session id>/<file name>, each
// written atomically (write_file_atomic). Idempotent by session id + name:
// storing identical content again reports AlreadyStored and writes nothing;
// different content for a stored name is a Conflict (never overwritten).
// This is where a decoded upload becomes an ACK or an ERROR reply, so the
// reply logic is testable without sockets.
//
// Thread-safe (an internal mutex serialises put()). One FileStore per DIR.
#include <filesystem>
#include <functional>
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
  // Creates `dir` if missing. Throws std::runtime_error naming the path.
  FileStore(std::filesystem::path dir, Validator validator = {});

  // Checks names (again: the store never trusts its caller), compares with a
  // stored file, runs the validator on new files, stores. Never throws for
  // bad input or I/O errors: they become ErrorReply (StorageFailed for I/O).
  std::variant<Ack, ErrorReply> put(const Upload& upload);

  std::filesystem::path path_of(const std::string& session_id, const std::string& name) const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  Validator validator_;
  std::mutex mutex_;
};

}  // namespace wandrec::net
