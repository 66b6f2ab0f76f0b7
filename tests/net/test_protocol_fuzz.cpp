// SPDX-License-Identifier: MIT
// Mutation fuzzing of the frame decoder (deterministic seed): for any bytes
// the decoder gives exactly one of frame / error / need-more, never reads or
// points past the input, and a decoded frame re-encodes to the same bytes.
#include <gtest/gtest.h>

#include <random>

#include "daemon/net/protocol.hpp"

namespace wandrec::net {
namespace {

void check_invariants(const std::string& b, const Limits& limits) {
  const DecodeResult r = decode_frame(b, limits);
  const int outcomes = (r.frame ? 1 : 0) + (r.error ? 1 : 0);
  ASSERT_LE(outcomes, 1);
  if (r.frame) {
    ASSERT_GE(r.consumed, kHeaderSize);
    ASSERT_LE(r.consumed, b.size());
    ASSERT_EQ(encode(*r.frame), b.substr(0, r.consumed));
  } else if (r.error) {
    ASSERT_FALSE(r.error->message.empty());
    // At most one past the last byte (a missing field at the end of the body).
    ASSERT_LE(r.error->offset, b.size()) << r.error->message;
  } else {
    ASSERT_GT(r.needed, b.size());
  }
}

TEST(ProtocolFuzz, MutatedFramesKeepTheDecoderInvariants) {
  const std::vector<std::string> seeds = {
      encode(make_upload("S-1", "take.mrs", "mrscript 1\nmethod m {\n}\n")),
      encode(make_upload("s", "x", "")),
      encode(Ack{"S-1", "take.mrs", sha256("a"), AckStatus::Stored}),
      encode(ErrorReply{ErrorCode::Conflict, 42, "S-1", "take.mrs", "already stored"}),
  };
  const Limits limits{64};
  std::mt19937 rng(20261212);
  std::size_t frames = 0, errors = 0, more = 0;
  for (int i = 0; i < 20000; ++i) {
    std::string b = seeds[rng() % seeds.size()];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int k = 0; k < edits; ++k) {
      switch (rng() % 4) {
        case 0:  // flip a byte, mostly in the header and the length fields
          if (!b.empty())
            b[rng() % std::min<std::size_t>(b.size(), rng() % 2 ? 40 : b.size())] ^=
                static_cast<char>(1u << (rng() % 8));
          break;
        case 1:  // truncate
          b.resize(rng() % (b.size() + 1));
          break;
        case 2:  // insert a byte
          b.insert(b.begin() + static_cast<std::ptrdiff_t>(rng() % (b.size() + 1)),
                   static_cast<char>(rng() & 0xff));
          break;
        default:  // set a length-carrying byte to an extreme
          if (b.size() > 16) b[8 + rng() % 9] = static_cast<char>(rng() % 2 ? 0xff : 0x00);
          break;
      }
    }
    check_invariants(b, limits);
    if (HasFatalFailure()) return;
    const auto r = decode_frame(b, limits);
    frames += r.frame ? 1 : 0;
    errors += r.error ? 1 : 0;
    more += (!r.frame && !r.error) ? 1 : 0;
  }
  // All three outcomes were exercised.
  EXPECT_GT(frames, 0u);
  EXPECT_GT(errors, 1000u);
  EXPECT_GT(more, 1000u);
}

}  // namespace
}  // namespace wandrec::net
