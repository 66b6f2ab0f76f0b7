// SPDX-License-Identifier: MIT
// Encoding and decoding of upload-protocol frames against the byte layouts
// of docs/protocol.md, and every rejection with its code and byte offset.
#include <gtest/gtest.h>

#include "daemon/net/protocol.hpp"
#include "net_test_util.hpp"

namespace wandrec::net {
namespace {

std::uint64_t be(const std::string& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) v = (v << 8) | static_cast<std::uint8_t>(b[at + i]);
  return v;
}

const std::string kPayload = std::string("line 1\n\0\x01\xff tail", 16);

DecodeError expect_error(const std::string& bytes, const Limits& limits = {}) {
  auto r = decode_frame(bytes, limits);
  EXPECT_FALSE(r.frame.has_value());
  if (!r.error) {
    ADD_FAILURE() << "expected a decode error";
    return {};
  }
  return *r.error;
}

TEST(Protocol, Sha256OfAbcIsTheFips180Vector) {
  EXPECT_EQ(to_hex(sha256("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(to_hex(sha256("")), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Protocol, UploadLayoutAndRoundTrip) {
  const Upload u = make_upload("S-01", "take.mrs", kPayload);
  const std::string f = encode(u);
  const std::size_t body = 1 + 4 + 1 + 8 + 8 + 32 + kPayload.size();
  ASSERT_EQ(f.size(), kHeaderSize + body);
  EXPECT_EQ(f.substr(0, 4), "WRUP");
  EXPECT_EQ(static_cast<std::uint8_t>(f[4]), 1);
  EXPECT_EQ(static_cast<std::uint8_t>(f[5]), 1);
  EXPECT_EQ(be(f, 6, 2), 0u);
  EXPECT_EQ(be(f, 8, 8), body);
  EXPECT_EQ(static_cast<std::uint8_t>(f[16]), 4);
  EXPECT_EQ(f.substr(17, 4), "S-01");
  EXPECT_EQ(static_cast<std::uint8_t>(f[21]), 8);
  EXPECT_EQ(f.substr(22, 8), "take.mrs");
  EXPECT_EQ(be(f, 30, 8), kPayload.size());
  EXPECT_EQ(f.substr(38, 32), std::string(reinterpret_cast<const char*>(u.sha256.data()), 32));
  EXPECT_EQ(f.substr(70), kPayload);

  auto r = decode_frame(f, {});
  ASSERT_TRUE(r.frame.has_value()) << (r.error ? r.error->message : "need more");
  EXPECT_EQ(r.consumed, f.size());
  const auto& d = std::get<Upload>(*r.frame);
  EXPECT_EQ(d.session_id, "S-01");
  EXPECT_EQ(d.name, "take.mrs");
  EXPECT_EQ(d.payload, kPayload);
  EXPECT_EQ(d.sha256, sha256(kPayload));
}

TEST(Protocol, AckLayoutAndRoundTrip) {
  const Ack a{"S-01", "take.mrs", sha256("x"), AckStatus::AlreadyStored};
  const std::string f = encode(a);
  ASSERT_EQ(f.size(), kHeaderSize + 1 + 4 + 1 + 8 + 32 + 1);
  EXPECT_EQ(static_cast<std::uint8_t>(f[5]), 2);
  EXPECT_EQ(static_cast<std::uint8_t>(f.back()), 1);
  auto r = decode_frame(f, {});
  ASSERT_TRUE(r.frame.has_value());
  const auto& d = std::get<Ack>(*r.frame);
  EXPECT_EQ(d.session_id, a.session_id);
  EXPECT_EQ(d.name, a.name);
  EXPECT_EQ(d.sha256, a.sha256);
  EXPECT_EQ(d.status, AckStatus::AlreadyStored);
}

TEST(Protocol, ErrorLayoutAndRoundTrip) {
  const ErrorReply e{ErrorCode::HashMismatch, 38, "S", "f.txt", "hash differs"};
  const std::string f = encode(e);
  ASSERT_EQ(f.size(), kHeaderSize + 2 + 8 + 1 + 1 + 1 + 5 + 2 + 12);
  EXPECT_EQ(static_cast<std::uint8_t>(f[5]), 3);
  EXPECT_EQ(be(f, 16, 2), 6u);
  EXPECT_EQ(be(f, 18, 8), 38u);
  auto r = decode_frame(f, {});
  ASSERT_TRUE(r.frame.has_value());
  const auto& d = std::get<ErrorReply>(*r.frame);
  EXPECT_EQ(d.code, ErrorCode::HashMismatch);
  EXPECT_EQ(d.offset, 38u);
  EXPECT_EQ(d.session_id, "S");
  EXPECT_EQ(d.name, "f.txt");
  EXPECT_EQ(d.message, "hash differs");
}

TEST(Protocol, HelloLayoutAndRoundTrip) {
  const std::string f = encode(Hello{"wand-07"});
  ASSERT_EQ(f.size(), kHeaderSize + 1 + 7);
  EXPECT_EQ(static_cast<std::uint8_t>(f[5]), 4);
  EXPECT_EQ(be(f, 8, 8), 8u);
  EXPECT_EQ(static_cast<std::uint8_t>(f[16]), 7);
  EXPECT_EQ(f.substr(17), "wand-07");
  auto r = decode_frame(f, {});
  ASSERT_TRUE(r.frame.has_value());
  EXPECT_EQ(r.consumed, f.size());
  EXPECT_EQ(std::get<Hello>(*r.frame).client, "wand-07");
}

TEST(Protocol, HelloWithABadClientNameIsRejectedAtTheOffendingByte) {
  const auto bad = [](const std::string& client) { return expect_error(encode(Hello{client})); };
  const auto slash = bad("a/b");
  EXPECT_EQ(slash.code, ErrorCode::BadClient);
  EXPECT_EQ(slash.offset, 18u);
  EXPECT_NE(slash.message.find("client name"), std::string::npos) << slash.message;
  const auto dot = bad(".hidden");
  EXPECT_EQ(dot.code, ErrorCode::BadClient);
  EXPECT_EQ(dot.offset, 17u);
  // an empty name: a body of one byte is below the minimum of two
  const auto empty = bad("");
  EXPECT_EQ(empty.code, ErrorCode::Malformed);
  EXPECT_EQ(empty.offset, 8u);
  std::string zero = encode(Hello{"x"});
  zero[16] = 0;  // length 0, one byte left over
  const auto e0 = expect_error(zero);
  EXPECT_EQ(e0.code, ErrorCode::BadClient);
  EXPECT_EQ(e0.offset, 17u);
  // a length above the session id limit of 64, in a body of legal size
  std::string over = encode(Hello{std::string(64, 'a')});
  over[16] = 65;
  const auto eo = expect_error(over);
  EXPECT_EQ(eo.code, ErrorCode::BadClient);
  EXPECT_EQ(eo.offset, 16u);
  // a body of 66 bytes: above the maximum of 1 + 64 from the header alone
  std::string longer = over + "a";
  longer[15] = 66;
  const auto el = expect_error(longer);
  EXPECT_EQ(el.code, ErrorCode::Malformed);
  EXPECT_EQ(el.offset, 8u);
  std::string trailing = encode(Hello{"ab"});
  trailing[16] = 1;  // "a" then one byte too many
  const auto et = expect_error(trailing);
  EXPECT_EQ(et.code, ErrorCode::Malformed);
  EXPECT_EQ(et.offset, 18u);
  EXPECT_EQ(to_string(ErrorCode::BadClient), "bad-client");
  EXPECT_TRUE(is_retryable(ErrorCode::BadClient));
}

TEST(Protocol, ErrorReplyWithoutNamesDecodes) {
  const ErrorReply e{ErrorCode::BadMagic, 0, "", "", "bad magic"};
  auto r = decode_frame(encode(e), {});
  ASSERT_TRUE(r.frame.has_value());
  EXPECT_EQ(std::get<ErrorReply>(*r.frame).code, ErrorCode::BadMagic);
}

TEST(Protocol, TwoFramesInOneStreamDecodeInTurn) {
  const std::string a = encode(make_upload("S", "a.txt", "alpha"));
  const std::string b = encode(Ack{"S", "a.txt", sha256("alpha"), AckStatus::Stored});
  const std::string stream = a + b;
  auto r1 = decode_frame(stream, {});
  ASSERT_TRUE(r1.frame.has_value());
  ASSERT_EQ(r1.consumed, a.size());
  auto r2 = decode_frame(std::string_view(stream).substr(r1.consumed), {});
  ASSERT_TRUE(r2.frame.has_value());
  EXPECT_TRUE(std::holds_alternative<Ack>(*r2.frame));
  EXPECT_EQ(r2.consumed, b.size());
}

TEST(Protocol, EveryTruncationOfAValidFrameNeedsMoreAndIsNoError) {
  const std::string f = encode(make_upload("S", "a.txt", kPayload));
  for (std::size_t n = 0; n < f.size(); ++n) {
    auto r = decode_frame(f.substr(0, n), {});
    EXPECT_FALSE(r.frame.has_value()) << n;
    EXPECT_FALSE(r.error.has_value()) << n << ": " << r.error->message;
    EXPECT_EQ(r.needed, n < kHeaderSize ? kHeaderSize : f.size()) << n;
  }
}

TEST(Protocol, WrongMagicIsReportedAtTheFirstBadByte) {
  std::string f = encode(make_upload("S", "a.txt", "x"));
  f[2] = 'X';
  auto e = expect_error(f);
  EXPECT_EQ(e.code, ErrorCode::BadMagic);
  EXPECT_EQ(e.offset, 2u);
  EXPECT_NE(e.message.find("byte 2"), std::string::npos) << e.message;
  // Detected from the very first byte, before a header is complete.
  auto one = expect_error("GET / HTTP/1.1\r\n");
  EXPECT_EQ(one.code, ErrorCode::BadMagic);
  EXPECT_EQ(one.offset, 0u);
}

TEST(Protocol, UnsupportedVersionUnknownTypeAndReservedBits) {
  const std::string good = encode(make_upload("S", "a.txt", "x"));
  std::string v = good;
  v[4] = 2;
  auto ev = expect_error(v);
  EXPECT_EQ(ev.code, ErrorCode::UnsupportedVersion);
  EXPECT_EQ(ev.offset, 4u);
  for (char type : {0, 5, 9}) {  // 1..4 are the types
    std::string t = good;
    t[5] = type;
    auto et = expect_error(t);
    EXPECT_EQ(et.code, ErrorCode::UnknownType) << int(type);
    EXPECT_EQ(et.offset, 5u) << int(type);
  }
  std::string r = good;
  r[7] = 1;
  auto er = expect_error(r);
  EXPECT_EQ(er.code, ErrorCode::Malformed);
  EXPECT_EQ(er.offset, 7u);
}

TEST(Protocol, OversizedBodyIsRejectedFromTheHeaderAlone) {
  std::string h = encode(make_upload("S", "a.txt", "x")).substr(0, kHeaderSize);
  for (int i = 0; i < 8; ++i) h[8 + i] = 0;
  h[10] = 1;  // body length 2^40
  auto e = expect_error(h);
  EXPECT_EQ(e.code, ErrorCode::SizeTooLarge);
  EXPECT_EQ(e.offset, 8u);
}

TEST(Protocol, PayloadAboveTheConfiguredLimitIsSizeTooLarge) {
  const Limits small{100};
  // Header check: body length above 1+64+1+128+8+32+100.
  auto e1 = expect_error(encode(make_upload("S", "a.txt", std::string(400, 'p'))), small);
  EXPECT_EQ(e1.code, ErrorCode::SizeTooLarge);
  EXPECT_EQ(e1.offset, 8u);
  // Body check: payload 101 > 100 while the body length passes the header check.
  auto e2 = expect_error(encode(make_upload("S", "a.txt", std::string(101, 'p'))), small);
  EXPECT_EQ(e2.code, ErrorCode::SizeTooLarge);
  EXPECT_EQ(e2.offset, 16u + 1 + 1 + 1 + 5);  // the payload size field
  EXPECT_EQ(e2.session_id, "S");
  EXPECT_EQ(e2.name, "a.txt");
  // Exactly at the limit is fine.
  EXPECT_TRUE(decode_frame(encode(make_upload("S", "a.txt", std::string(100, 'p'))), small)
                  .frame.has_value());
}

TEST(Protocol, HashMismatchPointsAtTheHashField) {
  Upload u = make_upload("S", "a.txt", "payload");
  u.payload[0] = 'P';
  auto e = expect_error(encode(u));
  EXPECT_EQ(e.code, ErrorCode::HashMismatch);
  EXPECT_EQ(e.offset, 16u + 1 + 1 + 1 + 5 + 8);
  EXPECT_EQ(e.session_id, "S");
  EXPECT_EQ(e.name, "a.txt");
  EXPECT_NE(e.message.find(to_hex(sha256("Payload"))), std::string::npos) << e.message;
}

TEST(Protocol, TraversalAndOtherBadNamesAreRejectedAtTheOffendingByte) {
  const std::size_t name_len_at = 16 + 1 + 1;  // session id "S"
  const std::size_t name_at = name_len_at + 1;
  struct Case {
    std::string name;
    std::size_t offset;
  };
  const Case cases[] = {{"../etc/passwd", name_at},
                        {"..", name_at},
                        {".hidden", name_at},
                        {"a/b", name_at + 1},
                        {"dir/../x", name_at + 3},
                        {"a\\b", name_at + 1},
                        {"a b", name_at + 1},
                        {std::string("a\0b", 3), name_at + 1},
                        {"caf\xc3\xa9", name_at + 3},
                        {"", name_at},
                        {std::string(129, 'n'), name_len_at}};
  for (const auto& c : cases) {
    auto e = expect_error(encode(make_upload("S", c.name, "x")));
    EXPECT_EQ(e.code, ErrorCode::BadName) << c.name;
    EXPECT_EQ(e.offset, c.offset) << c.name << ": " << e.message;
  }
  for (const std::string& ok :
       std::initializer_list<std::string>{"take-01.mrs", "A_b.c-9", "x", std::string(128, 'n')}) {
    EXPECT_TRUE(decode_frame(encode(make_upload("S", ok, "x")), {}).frame.has_value()) << ok;
  }
}

TEST(Protocol, BadSessionIdIsRejected) {
  for (const std::string& sid :
       std::initializer_list<std::string>{"../up", "a/b", ".s", "", std::string(65, 's')}) {
    auto e = expect_error(encode(make_upload(sid, "a.txt", "x")));
    EXPECT_EQ(e.code, ErrorCode::BadSessionId) << sid;
    EXPECT_GE(e.offset, 16u) << sid;
    EXPECT_LE(e.offset, 17u + sid.size()) << sid;
  }
}

TEST(Protocol, LengthsThatDisagreeAreMalformed) {
  // Body length one larger than the fields imply (one stray byte appended).
  std::string f = encode(make_upload("S", "a.txt", "x"));
  f[15] = static_cast<char>(f[15] + 1);
  f.push_back('z');
  auto e = expect_error(f);
  EXPECT_EQ(e.code, ErrorCode::Malformed);
  EXPECT_EQ(e.offset, 16u + 1 + 1 + 1 + 5);
  // Body length one smaller than the fields imply (last payload byte cut).
  std::string c = encode(make_upload("S", "a.txt", "xy"));
  c[15] = static_cast<char>(c[15] - 1);
  c.pop_back();
  auto ec = expect_error(c);
  EXPECT_EQ(ec.code, ErrorCode::Malformed);
  EXPECT_EQ(ec.offset, 16u + 1 + 1 + 1 + 5);
  // A name length pointing beyond the body.
  std::string g = encode(make_upload("S", "a.txt", ""));
  g[18] = 100;
  auto eg = expect_error(g);
  EXPECT_EQ(eg.code, ErrorCode::Malformed);
  EXPECT_EQ(eg.offset, 19u);
  // A body shorter than any upload can be.
  std::string h = g.substr(0, kHeaderSize);
  for (int i = 8; i < 16; ++i) h[i] = 0;
  h[15] = 3;
  auto eh = expect_error(h + "abc");
  EXPECT_EQ(eh.code, ErrorCode::Malformed);
  EXPECT_EQ(eh.offset, 8u);
}

TEST(Protocol, AckWithBadStatusOrTrailingBytesIsMalformed) {
  std::string f = encode(Ack{"S", "a.txt", sha256("x"), AckStatus::Stored});
  for (char status : {2, 7}) {  // 0 stored, 1 already stored
    std::string bad = f;
    bad.back() = status;
    auto e = expect_error(bad);
    EXPECT_EQ(e.code, ErrorCode::Malformed) << int(status);
    EXPECT_EQ(e.offset, f.size() - 1) << int(status);
  }
  std::string longer = f + "!";
  longer[15] = static_cast<char>(longer[15] + 1);
  auto e2 = expect_error(longer);
  EXPECT_EQ(e2.code, ErrorCode::Malformed);
  EXPECT_EQ(e2.offset, f.size());
}

TEST(Protocol, CheckNameAndErrorCodeNames) {
  EXPECT_FALSE(check_file_name("ok.mrs"));
  ASSERT_TRUE(check_file_name("../x"));
  EXPECT_NE(check_file_name("../x")->find("starts with '.'"), std::string::npos);
  EXPECT_NE(check_file_name("a/x")->find("'/'"), std::string::npos);
  EXPECT_EQ(to_string(ErrorCode::SizeTooLarge), "size-too-large");
  EXPECT_EQ(to_string(static_cast<ErrorCode>(99)), "unknown-99");
  EXPECT_TRUE(is_retryable(ErrorCode::StorageFailed));
  EXPECT_TRUE(is_retryable(ErrorCode::HashMismatch));
  EXPECT_FALSE(is_retryable(ErrorCode::Conflict));
  EXPECT_FALSE(is_retryable(ErrorCode::BadName));
}

TEST(Protocol, TheLargestPayloadLimitDoesNotOverflow) {
  const Limits any{~0ull};
  const std::string frame = encode(make_upload("S", "a.txt", std::string(300, 'x')));
  auto r = decode_frame(frame, any);
  ASSERT_FALSE(r.error) << r.error->message;
  ASSERT_TRUE(r.frame);
  EXPECT_EQ(std::get<Upload>(*r.frame).payload.size(), 300u);
  EXPECT_EQ(upload_body_length(64, 128, ~0ull), ~0ull);
  // A body length that cannot be held is refused from the header.
  std::string huge = frame.substr(0, kHeaderSize);
  for (int i = 8; i < 16; ++i) huge[i] = '\xff';
  auto h = decode_frame(huge, any);
  ASSERT_TRUE(h.error);
  EXPECT_EQ(h.error->code, ErrorCode::SizeTooLarge);
  EXPECT_EQ(h.error->offset, 8u);
}

TEST(Protocol, UploadHeadMatchesTheWholeFrameDecoder) {
  const Upload u = make_upload("S-01", "take.mrs", test::pattern(1000, 4));
  const std::string f = encode(u);
  // Need-more until the fields are there, then the head without the payload.
  auto early = decode_upload_head(std::string_view(f).substr(0, 20), {});
  EXPECT_FALSE(early.head);
  EXPECT_FALSE(early.error);
  EXPECT_EQ(early.needed, kMaxUploadHead);
  auto r = decode_upload_head(std::string_view(f).substr(0, kMaxUploadHead), {});
  ASSERT_TRUE(r.head);
  EXPECT_EQ(r.head->session_id, "S-01");
  EXPECT_EQ(r.head->name, "take.mrs");
  EXPECT_EQ(r.head->payload_size, 1000u);
  EXPECT_EQ(r.head->sha256, u.sha256);
  EXPECT_EQ(r.head->size, f.size() - 1000);
  // A bad name gives the same code, offset and message as decode_frame.
  const std::string bad = encode(make_upload("S", "../x", "y"));
  auto whole = decode_frame(bad, {});
  auto head = decode_upload_head(bad, {});
  ASSERT_TRUE(whole.error);
  ASSERT_TRUE(head.error);
  EXPECT_EQ(head.error->code, ErrorCode::BadName);
  EXPECT_EQ(head.error->offset, whole.error->offset);
  EXPECT_EQ(head.error->message, whole.error->message);
}

}  // namespace
}  // namespace wandrec::net
