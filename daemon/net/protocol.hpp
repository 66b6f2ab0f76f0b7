// SPDX-License-Identifier: MIT
#pragma once
// The wandrec upload protocol (docs/protocol.md): framed binary messages over
// TCP. A client sends UPLOAD frames; the server answers each with an ACK
// (carrying the SHA-256 it stored) or an ERROR (code, byte offset, message).
//
// Everything here is a pure function on byte strings: no I/O, no state,
// thread-safe. Decoding never throws on bad input; it reports the first
// problem with an error code, the byte offset (from the start of the frame)
// of the offending field and a message naming it.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace wandrec::net {

inline constexpr std::array<char, 4> kMagic = {'W', 'R', 'U', 'P'};
inline constexpr std::uint8_t kVersion = 1;
inline constexpr std::size_t kHeaderSize = 16;
inline constexpr std::size_t kMaxSessionIdLength = 64;
inline constexpr std::size_t kMaxNameLength = 128;
inline constexpr std::size_t kMaxMessageLength = 4096;
inline constexpr std::uint64_t kDefaultMaxPayload = 16ull << 20;  // 16 MiB
// Offset value of an error that is not about one byte of the frame.
inline constexpr std::uint64_t kNoOffset = ~0ull;

enum class FrameType : std::uint8_t { Upload = 1, Ack = 2, Error = 3, Hello = 4 };

enum class ErrorCode : std::uint16_t {
  BadMagic = 1,            // first four bytes are not "WRUP"
  UnsupportedVersion = 2,  // version byte is not kVersion
  UnknownType = 3,         // type byte is not a known frame type (or not a request)
  Malformed = 4,           // reserved bits set, lengths inconsistent, frame truncated
  SizeTooLarge = 5,        // payload larger than the receiver's limit
  HashMismatch = 6,        // SHA-256 of the payload differs from the frame's hash
  BadName = 7,             // file name fails the name rule (path traversal, ...)
  BadSessionId = 8,        // session id fails the name rule
  ValidationFailed = 9,    // the receiver's content validator rejected the file
  Conflict = 10,           // a different file with this session id + name is stored
  StorageFailed = 11,      // the receiver could not store the file (retryable)
  BadClient = 12,          // a HELLO's client name fails the name rule
};

// "bad-magic", "size-too-large", ...; "unknown-<n>" for codes not listed.
std::string to_string(ErrorCode code);
// Whether a client should resend the same file later (StorageFailed,
// HashMismatch, BadClient: the wand's name, not the file, was refused);
// every other error is permanent for that file.
bool is_retryable(ErrorCode code);

using Sha256 = std::array<std::uint8_t, 32>;
Sha256 sha256(std::string_view data);
// SHA-256 over data given in pieces.
class Sha256Hasher {
 public:
  Sha256Hasher();
  ~Sha256Hasher();
  Sha256Hasher(const Sha256Hasher&) = delete;
  Sha256Hasher& operator=(const Sha256Hasher&) = delete;
  void update(std::string_view data);
  Sha256 finish();  // then the hasher starts over

 private:
  void* ctx_;  // EVP_MD_CTX
};
std::string to_hex(const Sha256& hash);

// Name rule for session ids (1..64 bytes) and file names (1..128 bytes):
// only [A-Za-z0-9._-], not starting with '.', hence no '/', no "..", no
// hidden files. Returns the reason when `text` breaks the rule.
std::optional<std::string> check_name(std::string_view text, std::size_t max_length);
inline std::optional<std::string> check_session_id(std::string_view s) {
  return check_name(s, kMaxSessionIdLength);
}
inline std::optional<std::string> check_file_name(std::string_view s) {
  return check_name(s, kMaxNameLength);
}
// The name a client gives in a HELLO unless told otherwise: the machine's
// host name when it keeps the session id rule, else "wand".
std::string host_client_name();

struct FrameHeader {
  std::uint8_t version = kVersion;
  FrameType type = FrameType::Upload;
  std::uint64_t body_length = 0;
};

struct Upload {
  std::string session_id;
  std::string name;
  Sha256 sha256{};  // of payload (encode does not recompute it)
  std::string payload;
};

enum class AckStatus : std::uint8_t {
  Stored = 0,         // the file was new and is now stored
  AlreadyStored = 1,  // an identical file was already stored (a resend)
};

struct Ack {
  std::string session_id;
  std::string name;
  Sha256 sha256{};
  AckStatus status = AckStatus::Stored;
};

struct ErrorReply {
  ErrorCode code = ErrorCode::Malformed;
  std::uint64_t offset = kNoOffset;  // byte offset in the rejected frame
  std::string session_id;            // echoed when known, else empty
  std::string name;                  // echoed when known, else empty
  std::string message;               // at most kMaxMessageLength bytes
};

// The client's own name, sent first on a plaintext link (over TLS the
// certificate's CN names the client). No reply when it is accepted.
struct Hello {
  std::string client;
};

using Frame = std::variant<Upload, Ack, ErrorReply, Hello>;

struct DecodeError {
  DecodeError() = default;
  DecodeError(ErrorCode c, std::uint64_t at, std::string msg, std::string sid = {},
              std::string file = {})
      : code(c),
        offset(at),
        message(std::move(msg)),
        session_id(std::move(sid)),
        name(std::move(file)) {}
  ErrorCode code = ErrorCode::Malformed;
  std::uint64_t offset = 0;
  std::string message;     // names the field and the offset
  std::string session_id;  // of an upload, when decoded before the error
  std::string name;        // of an upload, when decoded before the error
};

// Limits a decoder enforces.
struct Limits {
  std::uint64_t max_payload = kDefaultMaxPayload;
};

// An Upload with its hash computed.
Upload make_upload(std::string session_id, std::string name, std::string payload);

// Encoders write exactly the layouts of docs/protocol.md. They do not check
// names (so tests can build bad frames); strings longer than their length
// field are truncated to the field's maximum.
std::string encode(const Upload& upload);
std::string encode(const Ack& ack);
std::string encode(const ErrorReply& error);
std::string encode(const Hello& hello);
std::string encode(const Frame& frame);

// Body length of an UPLOAD frame with these field sizes (saturates at
// UINT64_MAX instead of wrapping around).
std::uint64_t upload_body_length(std::size_t session_id_length, std::size_t name_length,
                                 std::uint64_t payload_length);

// Decodes and checks the 16-byte header (magic, version, type, reserved,
// body length against the limits). `bytes` may be shorter than a header: the
// bytes present are checked (so a wrong magic is reported after one byte)
// and, if they are fine, std::nullopt in `header` means "need more".
struct HeaderResult {
  std::optional<FrameHeader> header;
  std::optional<DecodeError> error;
};
HeaderResult decode_header(std::string_view bytes, const Limits& limits);

// Incremental decoder: `bytes` is the start of a stream. Result is exactly
// one of: a frame (consumed = its size), an error, or need-more (neither set;
// `needed` = total bytes the frame needs, or kHeaderSize while the header is
// incomplete).
struct DecodeResult {
  std::optional<Frame> frame;
  std::optional<DecodeError> error;
  std::size_t consumed = 0;
  std::size_t needed = 0;
};
DecodeResult decode_frame(std::string_view bytes, const Limits& limits);

// The fields of an UPLOAD frame before its payload, for a receiver that
// streams the payload elsewhere instead of holding the frame in memory.
struct UploadHead {
  std::string session_id;
  std::string name;
  std::uint64_t payload_size = 0;
  Sha256 sha256{};
  std::size_t size = 0;  // bytes of header + fields; the payload starts here
};
// `bytes` is the start of a frame whose header decode_header accepted as an
// UPLOAD. Result is exactly one of: the head, an error (the same codes,
// offsets and messages decode_frame gives), or need-more (`needed` = bytes
// required, at most kMaxUploadHead).
struct UploadHeadResult {
  std::optional<UploadHead> head;
  std::optional<DecodeError> error;
  std::size_t needed = 0;
};
inline constexpr std::size_t kMaxUploadHead =
    kHeaderSize + 1 + kMaxSessionIdLength + 1 + kMaxNameLength + 8 + 32;
UploadHeadResult decode_upload_head(std::string_view bytes, const Limits& limits);
// The error for a payload whose SHA-256 is `actual` instead of head.sha256.
DecodeError hash_mismatch(const UploadHead& head, const Sha256& actual);

}  // namespace wandrec::net
