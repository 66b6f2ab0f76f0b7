// SPDX-License-Identifier: MIT
#include "daemon/net/protocol.hpp"

#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace wandrec::net {
namespace {

constexpr std::uint64_t kMaxAckBody = 1 + kMaxSessionIdLength + 1 + kMaxNameLength + 32 + 1;
constexpr std::uint64_t kMaxErrorBody =
    2 + 8 + 1 + kMaxSessionIdLength + 1 + kMaxNameLength + 2 + kMaxMessageLength;

void put_u8(std::string& out, std::uint8_t v) {
  out.push_back(static_cast<char>(v));
}
void put_be(std::string& out, std::uint64_t v, int bytes) {
  for (int i = bytes - 1; i >= 0; --i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
void put_str8(std::string& out, std::string_view s, std::size_t max) {
  s = s.substr(0, std::min(max, s.size()));
  put_u8(out, static_cast<std::uint8_t>(s.size()));
  out.append(s);
}
void put_hash(std::string& out, const Sha256& h) {
  out.append(reinterpret_cast<const char*>(h.data()), h.size());
}
std::string header(FrameType type, std::uint64_t body_length) {
  std::string out(kMagic.begin(), kMagic.end());
  put_u8(out, kVersion);
  put_u8(out, static_cast<std::uint8_t>(type));
  put_be(out, 0, 2);
  put_be(out, body_length, 8);
  return out;
}

std::uint64_t get_be(std::string_view b, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | static_cast<std::uint8_t>(b[at + i]);
  return v;
}

std::string byte_repr(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (u >= 0x21 && u < 0x7f) return std::string("'") + c + "'";
  static const char* hex = "0123456789abcdef";
  return std::string("0x") + hex[u >> 4] + hex[u & 15];
}

// First violation of the name rule: index of the offending byte and reason.
struct Violation {
  std::size_t index;
  std::string reason;
};
std::optional<Violation> name_violation(std::string_view s, std::size_t max) {
  if (s.empty()) return Violation{0, "is empty"};
  if (s.size() > max)
    return Violation{max, "is " + std::to_string(s.size()) + " bytes long (at most " +
                              std::to_string(max) + ")"};
  if (s[0] == '.') return Violation{0, "starts with '.'"};
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok)
      return Violation{i, "has byte " + byte_repr(c) + " at index " + std::to_string(i) +
                              " (allowed: A-Z a-z 0-9 . _ -)"};
  }
  return std::nullopt;
}

// Reads fields of one complete frame, tracking the absolute offset.
class Cursor {
 public:
  Cursor(std::string_view frame, std::size_t pos) : b_(frame), pos_(pos) {}
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return b_.size() - pos_; }
  // Fails with a Malformed error when fewer than n bytes are left.
  std::optional<DecodeError> need(std::size_t n, const char* field) const {
    if (left() >= n) return std::nullopt;
    return DecodeError{ErrorCode::Malformed, pos_,
                       std::string("frame too short for ") + field + " at byte " +
                           std::to_string(pos_) + ": needs " + std::to_string(n) +
                           " bytes, the body length leaves " + std::to_string(left())};
  }
  std::uint64_t be(int bytes) {
    const auto v = get_be(b_, pos_, bytes);
    pos_ += static_cast<std::size_t>(bytes);
    return v;
  }
  std::string_view take(std::size_t n) {
    const auto v = b_.substr(pos_, n);
    pos_ += n;
    return v;
  }
  Sha256 hash() {
    Sha256 h{};
    std::copy_n(b_.begin() + static_cast<std::ptrdiff_t>(pos_), h.size(), h.begin());
    pos_ += h.size();
    return h;
  }

 private:
  std::string_view b_;
  std::size_t pos_;
};

#define WANDREC_NEED(cur, n, field)           \
  do {                                        \
    if (auto e_ = (cur).need((n), (field))) { \
      e_->session_id = sid;                   \
      e_->name = name;                        \
      return *e_;                             \
    }                                         \
  } while (0)

// A length-prefixed (u8) name field checked against the name rule.
std::optional<DecodeError> read_name(Cursor& c, const char* field, std::size_t max, ErrorCode code,
                                     bool allow_any, std::string& out, const std::string& sid,
                                     const std::string& name) {
  WANDREC_NEED(c, 1, (std::string(field) + " length").c_str());
  const std::size_t len_at = c.pos();
  const auto len = static_cast<std::size_t>(c.be(1));
  if (len > max)
    return DecodeError{code, len_at,
                       std::string(field) + " length " + std::to_string(len) + " at byte " +
                           std::to_string(len_at) + " exceeds " + std::to_string(max),
                       sid, name};
  WANDREC_NEED(c, len, field);
  const std::size_t at = c.pos();
  out = std::string(c.take(len));
  if (!allow_any) {
    if (auto v = name_violation(out, max))
      return DecodeError{code, at + (len == 0 ? 0 : v->index),
                         std::string(field) + " at byte " + std::to_string(at) + " " + v->reason,
                         sid, name};
  }
  return std::nullopt;
}

// The session id and file name fields. Strict (upload, ack): both must be
// valid names, and once read they name the frame in later errors (sid,
// name). An error reply echoes whatever it was sent: any bytes, and its
// own errors stay unnamed.
std::optional<DecodeError> read_ids(Cursor& c, bool strict, std::string& session_id,
                                    std::string& file, std::string& sid, std::string& name) {
  if (auto e = read_name(c, "session id", kMaxSessionIdLength,
                         strict ? ErrorCode::BadSessionId : ErrorCode::Malformed, !strict,
                         session_id, sid, name))
    return e;
  if (strict) sid = session_id;
  if (auto e =
          read_name(c, "file name", kMaxNameLength,
                    strict ? ErrorCode::BadName : ErrorCode::Malformed, !strict, file, sid, name))
    return e;
  if (strict) name = file;
  return std::nullopt;
}

using BodyResult = std::variant<Frame, DecodeError>;

// The fields before the payload. `frame` holds at least those fields or
// the whole frame; `body` is the header's body length.
std::variant<UploadHead, DecodeError> read_upload_head(std::string_view frame, std::uint64_t body,
                                                       const Limits& limits) {
  Cursor c(frame, kHeaderSize);
  UploadHead u;
  std::string sid, name;
  if (auto e = read_ids(c, true, u.session_id, u.name, sid, name)) return *e;
  WANDREC_NEED(c, 8, "payload size");
  const std::size_t size_at = c.pos();
  const std::uint64_t size = c.be(8);
  if (size > limits.max_payload)
    return DecodeError{ErrorCode::SizeTooLarge, size_at,
                       "payload size " + std::to_string(size) + " at byte " +
                           std::to_string(size_at) + " exceeds the limit of " +
                           std::to_string(limits.max_payload) + " bytes",
                       sid, name};
  const std::uint64_t expect = upload_body_length(sid.size(), name.size(), size);
  if (expect != body)
    return DecodeError{ErrorCode::Malformed, size_at,
                       "payload size " + std::to_string(size) + " at byte " +
                           std::to_string(size_at) + " implies a body of " +
                           std::to_string(expect) + " bytes, the header says " +
                           std::to_string(body),
                       sid, name};
  WANDREC_NEED(c, 32, "SHA-256");
  u.sha256 = c.hash();
  u.payload_size = size;
  u.size = c.pos();
  return u;
}

BodyResult decode_upload(std::string_view frame, const Limits& limits) {
  auto h = read_upload_head(frame, frame.size() - kHeaderSize, limits);
  if (auto* e = std::get_if<DecodeError>(&h)) return std::move(*e);
  auto& head = std::get<UploadHead>(h);
  Upload u{std::move(head.session_id), std::move(head.name), head.sha256,
           std::string(frame.substr(head.size))};
  const Sha256 actual = sha256(u.payload);
  if (actual != u.sha256) {
    head.session_id = u.session_id;
    head.name = u.name;
    return hash_mismatch(head, actual);
  }
  return Frame{std::move(u)};
}

std::optional<DecodeError> trailing(const Cursor& c, const std::string& sid,
                                    const std::string& name) {
  if (c.left() == 0) return std::nullopt;
  return DecodeError{ErrorCode::Malformed, c.pos(),
                     std::to_string(c.left()) + " unexpected bytes after the last field at byte " +
                         std::to_string(c.pos()),
                     sid, name};
}

BodyResult decode_ack(std::string_view frame) {
  Cursor c(frame, kHeaderSize);
  Ack a;
  std::string sid, name;
  if (auto e = read_ids(c, true, a.session_id, a.name, sid, name)) return *e;
  WANDREC_NEED(c, 32, "SHA-256");
  a.sha256 = c.hash();
  WANDREC_NEED(c, 1, "ack status");
  const std::size_t st_at = c.pos();
  const auto st = c.be(1);
  if (st > 1)
    return DecodeError{ErrorCode::Malformed, st_at,
                       "ack status " + std::to_string(st) + " at byte " + std::to_string(st_at) +
                           " is not 0 (stored) or 1 (already stored)",
                       sid, name};
  a.status = static_cast<AckStatus>(st);
  if (auto e = trailing(c, sid, name)) return *e;
  return Frame{std::move(a)};
}

BodyResult decode_hello(std::string_view frame) {
  Cursor c(frame, kHeaderSize);
  Hello h;
  const std::string none;
  if (auto e = read_name(c, "client name", kMaxSessionIdLength, ErrorCode::BadClient, false,
                         h.client, none, none))
    return *e;
  if (auto e = trailing(c, none, none)) return *e;
  return Frame{std::move(h)};
}

BodyResult decode_error(std::string_view frame) {
  Cursor c(frame, kHeaderSize);
  ErrorReply r;
  std::string sid, name;
  WANDREC_NEED(c, 2, "error code");
  r.code = static_cast<ErrorCode>(c.be(2));
  WANDREC_NEED(c, 8, "error offset");
  r.offset = c.be(8);
  if (auto e = read_ids(c, false, r.session_id, r.name, sid, name)) return *e;
  WANDREC_NEED(c, 2, "message length");
  const std::size_t len_at = c.pos();
  const auto len = static_cast<std::size_t>(c.be(2));
  if (len > kMaxMessageLength)
    return DecodeError{ErrorCode::Malformed, len_at,
                       "message length " + std::to_string(len) + " at byte " +
                           std::to_string(len_at) + " exceeds " + std::to_string(kMaxMessageLength),
                       sid, name};
  WANDREC_NEED(c, len, "message");
  r.message = std::string(c.take(len));
  if (auto e = trailing(c, sid, name)) return *e;
  return Frame{std::move(r)};
}

#undef WANDREC_NEED

}  // namespace

std::string to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::BadMagic: return "bad-magic";
    case ErrorCode::UnsupportedVersion: return "unsupported-version";
    case ErrorCode::UnknownType: return "unknown-type";
    case ErrorCode::Malformed: return "malformed";
    case ErrorCode::SizeTooLarge: return "size-too-large";
    case ErrorCode::HashMismatch: return "hash-mismatch";
    case ErrorCode::BadName: return "bad-name";
    case ErrorCode::BadSessionId: return "bad-session-id";
    case ErrorCode::ValidationFailed: return "validation-failed";
    case ErrorCode::Conflict: return "conflict";
    case ErrorCode::StorageFailed: return "storage-failed";
    case ErrorCode::BadClient: return "bad-client";
  }
  return "unknown-" + std::to_string(static_cast<unsigned>(code));
}

bool is_retryable(ErrorCode code) {
  return code == ErrorCode::StorageFailed || code == ErrorCode::HashMismatch ||
         code == ErrorCode::BadClient;
}

Sha256 sha256(std::string_view data) {
  Sha256 out{};
  unsigned int len = 0;
  if (EVP_Digest(data.data(), data.size(), out.data(), &len, EVP_sha256(), nullptr) != 1 ||
      len != out.size())
    throw std::runtime_error("OpenSSL SHA-256 failed");
  return out;
}

Sha256Hasher::Sha256Hasher() : ctx_(EVP_MD_CTX_new()) {
  if (!ctx_ || EVP_DigestInit_ex(static_cast<EVP_MD_CTX*>(ctx_), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("OpenSSL SHA-256 failed");
}

Sha256Hasher::~Sha256Hasher() {
  EVP_MD_CTX_free(static_cast<EVP_MD_CTX*>(ctx_));
}

void Sha256Hasher::update(std::string_view data) {
  if (EVP_DigestUpdate(static_cast<EVP_MD_CTX*>(ctx_), data.data(), data.size()) != 1)
    throw std::runtime_error("OpenSSL SHA-256 failed");
}

Sha256 Sha256Hasher::finish() {
  Sha256 out{};
  unsigned int len = 0;
  auto* ctx = static_cast<EVP_MD_CTX*>(ctx_);
  if (EVP_DigestFinal_ex(ctx, out.data(), &len) != 1 || len != out.size() ||
      EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("OpenSSL SHA-256 failed");
  return out;
}

std::string to_hex(const Sha256& hash) {
  static const char* hex = "0123456789abcdef";
  std::string s;
  s.reserve(64);
  for (auto b : hash) {
    s.push_back(hex[b >> 4]);
    s.push_back(hex[b & 15]);
  }
  return s;
}

std::optional<std::string> check_name(std::string_view text, std::size_t max_length) {
  if (auto v = name_violation(text, max_length)) return "'" + std::string(text) + "' " + v->reason;
  return std::nullopt;
}

std::string host_client_name() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0 || check_session_id(host)) return "wand";
  return host;
}

Upload make_upload(std::string session_id, std::string name, std::string payload) {
  Upload u{std::move(session_id), std::move(name), {}, std::move(payload)};
  u.sha256 = sha256(u.payload);
  return u;
}

std::uint64_t upload_body_length(std::size_t session_id_length, std::size_t name_length,
                                 std::uint64_t payload_length) {
  const std::uint64_t fields = 1 + session_id_length + 1 + name_length + 8 + 32;
  if (payload_length > ~0ull - fields) return ~0ull;
  return fields + payload_length;
}

std::string encode(const Upload& u) {
  const auto sid = std::string_view(u.session_id).substr(0, 255);
  const auto name = std::string_view(u.name).substr(0, 255);
  std::string out =
      header(FrameType::Upload, upload_body_length(sid.size(), name.size(), u.payload.size()));
  out.reserve(out.size() + 300 + u.payload.size());
  put_str8(out, sid, 255);
  put_str8(out, name, 255);
  put_be(out, u.payload.size(), 8);
  put_hash(out, u.sha256);
  out.append(u.payload);
  return out;
}

std::string encode(const Ack& a) {
  std::string body;
  put_str8(body, a.session_id, 255);
  put_str8(body, a.name, 255);
  put_hash(body, a.sha256);
  put_u8(body, static_cast<std::uint8_t>(a.status));
  return header(FrameType::Ack, body.size()) + body;
}

std::string encode(const ErrorReply& r) {
  std::string body;
  put_be(body, static_cast<std::uint16_t>(r.code), 2);
  put_be(body, r.offset, 8);
  put_str8(body, r.session_id, kMaxSessionIdLength);
  put_str8(body, r.name, kMaxNameLength);
  const auto msg = std::string_view(r.message).substr(0, kMaxMessageLength);
  put_be(body, msg.size(), 2);
  body.append(msg);
  return header(FrameType::Error, body.size()) + body;
}

std::string encode(const Hello& h) {
  std::string body;
  put_str8(body, h.client, kMaxSessionIdLength);
  return header(FrameType::Hello, body.size()) + body;
}

std::string encode(const Frame& frame) {
  return std::visit([](const auto& f) { return encode(f); }, frame);
}

HeaderResult decode_header(std::string_view b, const Limits& limits) {
  HeaderResult r;
  for (std::size_t i = 0; i < kMagic.size() && i < b.size(); ++i) {
    if (b[i] != kMagic[i]) {
      r.error = DecodeError{ErrorCode::BadMagic, i,
                            "bad magic: byte " + std::to_string(i) + " is " + byte_repr(b[i]) +
                                ", expected " + byte_repr(kMagic[i]) + " (frames start with WRUP)"};
      return r;
    }
  }
  if (b.size() > 4 && static_cast<std::uint8_t>(b[4]) != kVersion) {
    r.error = DecodeError{
        ErrorCode::UnsupportedVersion, 4,
        "unsupported protocol version " + std::to_string(static_cast<std::uint8_t>(b[4])) +
            " at byte 4 (this side speaks version " + std::to_string(kVersion) + ")"};
    return r;
  }
  if (b.size() > 5) {
    const auto t = static_cast<std::uint8_t>(b[5]);
    if (t < 1 || t > 4) {
      r.error = DecodeError{ErrorCode::UnknownType, 5,
                            "unknown frame type " + std::to_string(t) +
                                " at byte 5 (1 = upload, 2 = ack, 3 = error, 4 = hello)"};
      return r;
    }
  }
  for (std::size_t i = 6; i < 8 && i < b.size(); ++i) {
    if (b[i] != 0) {
      r.error = DecodeError{
          ErrorCode::Malformed, i,
          "reserved byte " + std::to_string(i) + " is " + byte_repr(b[i]) + ", must be 0"};
      return r;
    }
  }
  if (b.size() < kHeaderSize) return r;
  FrameHeader h;
  h.version = static_cast<std::uint8_t>(b[4]);
  h.type = static_cast<FrameType>(b[5]);
  h.body_length = get_be(b, 8, 8);
  std::uint64_t min = 0, max = 0;
  switch (h.type) {
    case FrameType::Upload:
      min = upload_body_length(1, 1, 0);
      max = upload_body_length(kMaxSessionIdLength, kMaxNameLength, limits.max_payload);
      break;
    case FrameType::Ack:
      min = 1 + 1 + 1 + 1 + 32 + 1;
      max = kMaxAckBody;
      break;
    case FrameType::Error:
      min = 2 + 8 + 1 + 1 + 2;
      max = kMaxErrorBody;
      break;
    case FrameType::Hello:
      min = 1 + 1;
      max = 1 + kMaxSessionIdLength;
      break;
  }
  if (h.body_length > max) {
    const bool upload = h.type == FrameType::Upload;
    r.error = DecodeError{
        upload ? ErrorCode::SizeTooLarge : ErrorCode::Malformed, 8,
        "body length " + std::to_string(h.body_length) + " at byte 8 exceeds the maximum of " +
            std::to_string(max) +
            (upload ? " (payload limit " + std::to_string(limits.max_payload) + " bytes)"
                    : std::string(" for this frame type"))};
    return r;
  }
  if (h.body_length < min) {
    r.error = DecodeError{ErrorCode::Malformed, 8,
                          "body length " + std::to_string(h.body_length) +
                              " at byte 8 is below the minimum of " + std::to_string(min) +
                              " for this frame type"};
    return r;
  }
  r.header = h;
  return r;
}

namespace {
// The complete header of `bytes`, or std::nullopt with the error or the
// need for more bytes set in `r`.
template <class Result>
std::optional<FrameHeader> header_of(std::string_view bytes, const Limits& limits, Result& r) {
  auto h = decode_header(bytes, limits);
  if (h.error) {
    r.error = std::move(h.error);
  } else if (!h.header) {
    r.needed = kHeaderSize;
  }
  return h.header;
}
}  // namespace

DecodeResult decode_frame(std::string_view bytes, const Limits& limits) {
  DecodeResult r;
  const auto header = header_of(bytes, limits, r);
  if (!header) return r;
  if (header->body_length > std::numeric_limits<std::size_t>::max() - kHeaderSize) {
    r.error = DecodeError{
        ErrorCode::SizeTooLarge, 8,
        "body length " + std::to_string(header->body_length) + " at byte 8 does not fit in memory"};
    return r;
  }
  const std::size_t total = kHeaderSize + static_cast<std::size_t>(header->body_length);
  r.needed = total;
  if (bytes.size() < total) return r;
  const auto frame = bytes.substr(0, total);
  BodyResult body;
  switch (header->type) {
    case FrameType::Upload: body = decode_upload(frame, limits); break;
    case FrameType::Ack: body = decode_ack(frame); break;
    case FrameType::Error: body = decode_error(frame); break;
    case FrameType::Hello: body = decode_hello(frame); break;
  }
  if (auto* e = std::get_if<DecodeError>(&body)) {
    r.error = std::move(*e);
  } else {
    r.frame = std::move(std::get<Frame>(body));
    r.consumed = total;
  }
  return r;
}

UploadHeadResult decode_upload_head(std::string_view bytes, const Limits& limits) {
  UploadHeadResult r;
  const auto header = header_of(bytes, limits, r);
  if (!header) return r;
  const std::uint64_t body = header->body_length;
  const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(
      kHeaderSize + std::min<std::uint64_t>(body, kMaxUploadHead), kMaxUploadHead));
  r.needed = want;
  if (bytes.size() < want) return r;
  auto head = read_upload_head(bytes.substr(0, want), body, limits);
  if (auto* e = std::get_if<DecodeError>(&head)) {
    r.error = std::move(*e);
  } else {
    r.head = std::move(std::get<UploadHead>(head));
  }
  return r;
}

DecodeError hash_mismatch(const UploadHead& head, const Sha256& actual) {
  const std::size_t hash_at = head.size - 32;
  return DecodeError{ErrorCode::HashMismatch, hash_at,
                     "SHA-256 at byte " + std::to_string(hash_at) + " is " + to_hex(head.sha256) +
                         ", the payload hashes to " + to_hex(actual),
                     head.session_id, head.name};
}

}  // namespace wandrec::net
