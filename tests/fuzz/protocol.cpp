// SPDX-License-Identifier: MIT
// Fuzz target: the upload protocol decoder (daemon/net/protocol.hpp), the
// bytes a receiver reads from a client and an uploader from a server. The
// first input byte picks the payload limit (so SizeTooLarge is reachable
// with small inputs), the rest is the stream. For any stream:
//  - decode_frame gives exactly one of frame / error / need-more;
//  - a frame lies within the input and re-encodes to exactly its bytes;
//    the names of an UPLOAD and a HELLO keep the name rule;
//  - an error has a message of at most kMaxMessageLength bytes and an
//    offset at most one past the input (or kNoOffset);
//  - need-more asks for more than the input holds;
//  - decode_header and decode_upload_head (the streaming receiver's
//    path) agree with decode_frame.
#include "daemon/net/protocol.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "tests/fuzz/fuzz_check.hpp"

using namespace wandrec::net;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Limits limits{data[0] < 128 ? std::uint64_t{data[0]} : kDefaultMaxPayload};
  const std::string_view in(reinterpret_cast<const char*>(data) + 1, size - 1);

  const DecodeResult r = decode_frame(in, limits);
  FUZZ_CHECK(!(r.frame && r.error));
  if (r.frame) {
    FUZZ_CHECK(r.consumed >= kHeaderSize && r.consumed <= in.size());
    FUZZ_CHECK(encode(*r.frame) == in.substr(0, r.consumed));
    if (const auto* u = std::get_if<Upload>(&*r.frame)) {
      FUZZ_CHECK(!check_session_id(u->session_id));
      FUZZ_CHECK(!check_file_name(u->name));
      FUZZ_CHECK(u->payload.size() <= limits.max_payload);
      FUZZ_CHECK(sha256(u->payload) == u->sha256);
    }
    if (const auto* h = std::get_if<Hello>(&*r.frame)) FUZZ_CHECK(!check_session_id(h->client));
  } else if (r.error) {
    FUZZ_CHECK(!r.error->message.empty());
    FUZZ_CHECK(r.error->message.size() <= kMaxMessageLength);
    FUZZ_CHECK(r.error->offset == kNoOffset || r.error->offset <= in.size());
  } else {
    FUZZ_CHECK(r.needed > in.size());
  }

  // The header alone: an error there is decode_frame's error.
  const HeaderResult h = decode_header(in, limits);
  FUZZ_CHECK(!(h.header && h.error));
  if (h.error) FUZZ_CHECK(r.error && r.error->code == h.error->code);
  if (r.frame) FUZZ_CHECK(h.header);

  // The streaming receiver's path: the head of an UPLOAD, then the payload.
  if (h.header && h.header->type == FrameType::Upload) {
    const UploadHeadResult u = decode_upload_head(in, limits);
    FUZZ_CHECK(!(u.head && u.error));
    if (u.head) {
      FUZZ_CHECK(u.head->size <= in.size() && u.head->size <= kMaxUploadHead);
      FUZZ_CHECK(u.head->payload_size <= limits.max_payload);
      if (r.frame) {
        const auto& up = std::get<Upload>(*r.frame);
        FUZZ_CHECK(up.session_id == u.head->session_id && up.name == u.head->name);
        FUZZ_CHECK(up.payload.size() == u.head->payload_size);
      }
    } else if (u.error) {
      // decode_frame waits for the whole frame before it looks at the fields.
      FUZZ_CHECK(!r.frame);
      if (r.error) FUZZ_CHECK(r.error->code == u.error->code && r.error->offset == u.error->offset);
    } else {
      FUZZ_CHECK(u.needed > in.size() && u.needed <= kMaxUploadHead);
    }
  }
  return 0;
}
