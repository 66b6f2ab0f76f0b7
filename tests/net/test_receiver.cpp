// SPDX-License-Identifier: MIT
// The receiver over loopback with a raw client: every rejection arrives as
// an ERROR reply with its code and offset, nothing bad reaches the disk, and
// the connection survives errors in a frame body.
#include <gtest/gtest.h>

#include "daemon/net/protocol.hpp"
#include "net_test_util.hpp"

namespace wandrec::net {
namespace {
using asio::ip::tcp;
using test::read_file;
using test::ReceiverThread;
using test::TempDir;

// A blocking client (a missing reply is caught by the CTest timeout).
class Client {
 public:
  explicit Client(std::uint16_t port) : socket_(io_) {
    socket_.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  }
  void send(const std::string& bytes) { asio::write(socket_, asio::buffer(bytes)); }
  void shutdown_send() { socket_.shutdown(tcp::socket::shutdown_send); }
  // The next frame from the server; std::nullopt when the server closed.
  std::optional<Frame> reply() {
    std::string buf;
    for (;;) {
      auto r = decode_frame(buf, {});
      if (r.error) throw std::runtime_error("undecodable reply: " + r.error->message);
      if (r.frame) return r.frame;
      std::string chunk(r.needed - buf.size(), '\0');
      asio::error_code ec;
      const std::size_t n = asio::read(socket_, asio::buffer(chunk), ec);
      if (ec == asio::error::eof && buf.empty() && n == 0) return std::nullopt;
      if (ec) throw std::runtime_error("reading the reply: " + ec.message());
      buf.append(chunk, 0, n);
    }
  }
  ErrorReply error_reply() {
    auto f = reply();
    if (!f) throw std::runtime_error("connection closed without a reply");
    if (!std::holds_alternative<ErrorReply>(*f)) throw std::runtime_error("reply is no error");
    return std::get<ErrorReply>(*f);
  }
  Ack ack() {
    auto f = reply();
    if (!f) throw std::runtime_error("connection closed without a reply");
    if (auto* e = std::get_if<ErrorReply>(&*f))
      throw std::runtime_error("error reply: " + e->message);
    return std::get<Ack>(*f);
  }

 private:
  asio::io_context io_;
  tcp::socket socket_;
};

struct ReceiverWire : ::testing::Test {
  TempDir tmp{"receiver"};
  std::filesystem::path dir = tmp.path / "in";
  std::mutex mutex;
  std::vector<RejectedEvent> rejections;
  std::unique_ptr<ReceiverThread> rx;

  void start(std::uint64_t max_payload = kDefaultMaxPayload, Validator v = {}) {
    ReceiverConfig cfg;
    cfg.dir = dir;
    cfg.max_payload = max_payload;
    cfg.validator = std::move(v);
    cfg.on_rejected = [this](const RejectedEvent& e) {
      std::lock_guard lock(mutex);
      rejections.push_back(e);
    };
    rx = std::make_unique<ReceiverThread>(cfg);
  }
  std::size_t rejected_count() {
    std::lock_guard lock(mutex);
    return rejections.size();
  }
};

TEST_F(ReceiverWire, StoresAnUploadAndAcksItsHash) {
  start();
  Client c(rx->port());
  const std::string content = test::pattern(200000, 9);
  c.send(encode(make_upload("S1", "take.json", content)));
  const Ack a = c.ack();
  EXPECT_EQ(a.session_id, "S1");
  EXPECT_EQ(a.name, "take.json");
  EXPECT_EQ(a.sha256, sha256(content));
  EXPECT_EQ(a.status, AckStatus::Stored);
  EXPECT_EQ(read_file(dir / "S1" / "take.json"), content);
  // Same connection, identical resend: acked again, not duplicated.
  c.send(encode(make_upload("S1", "take.json", content)));
  EXPECT_EQ(c.ack().status, AckStatus::AlreadyStored);
  EXPECT_EQ(test::count_files(dir), 1u);
}

TEST_F(ReceiverWire, WrongMagicGetsAnErrorAndTheConnectionIsClosed) {
  start();
  Client c(rx->port());
  c.send("GET / HTTP/1.1\r\nHost: x\r\n\r\n");
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::BadMagic);
  EXPECT_EQ(e.offset, 0u);
  EXPECT_NE(e.message.find("WRUP"), std::string::npos) << e.message;
  EXPECT_FALSE(c.reply().has_value());  // closed after a header error
  EXPECT_EQ(rejected_count(), 1u);
}

TEST_F(ReceiverWire, PayloadAboveTheLimitIsRejectedWithoutBeingStored) {
  start(1000);
  Client c(rx->port());
  c.send(encode(make_upload("S", "big.bin", test::pattern(5000, 1))));
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::SizeTooLarge);
  EXPECT_EQ(e.offset, 8u);
  EXPECT_NE(e.message.find("1000"), std::string::npos) << e.message;
  EXPECT_FALSE(c.reply().has_value());
  EXPECT_FALSE(std::filesystem::exists(dir / "S"));
}

TEST_F(ReceiverWire, HashMismatchIsReportedAndTheConnectionStaysUsable) {
  start();
  Client c(rx->port());
  Upload u = make_upload("S", "a.txt", "the content");
  u.payload[0] = 'T';
  c.send(encode(u));
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::HashMismatch);
  EXPECT_EQ(e.offset, 16u + 1 + 1 + 1 + 5 + 8);
  EXPECT_EQ(e.session_id, "S");
  EXPECT_EQ(e.name, "a.txt");
  EXPECT_FALSE(std::filesystem::exists(dir / "S" / "a.txt"));
  c.send(encode(make_upload("S", "a.txt", "the content")));
  EXPECT_EQ(c.ack().status, AckStatus::Stored);
  EXPECT_EQ(read_file(dir / "S" / "a.txt"), "the content");
}

TEST_F(ReceiverWire, TraversalNamesNeverLeaveTheDirectory) {
  start();
  Client c(rx->port());
  for (const std::string& name :
       std::initializer_list<std::string>{"../evil", "a/../../evil", ".evil"}) {
    c.send(encode(make_upload("S", name, "x")));
    const ErrorReply e = c.error_reply();
    EXPECT_EQ(e.code, ErrorCode::BadName) << name;
    EXPECT_NE(e.message.find("file name"), std::string::npos) << e.message;
  }
  c.send(encode(make_upload("..", "evil", "x")));
  EXPECT_EQ(c.error_reply().code, ErrorCode::BadSessionId);
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "evil"));
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "in" / "evil"));
  EXPECT_EQ(test::count_files(tmp.path), 0u);
  EXPECT_EQ(rejected_count(), 4u);
}

TEST_F(ReceiverWire, TruncatedFrameGetsAMalformedReplyNamingTheOffset) {
  start();
  Client c(rx->port());
  const std::string f = encode(make_upload("S", "a.txt", test::pattern(1000, 2)));
  c.send(f.substr(0, 300));
  c.shutdown_send();
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::Malformed);
  EXPECT_EQ(e.offset, 300u);
  EXPECT_NE(e.message.find("300 of " + std::to_string(f.size())), std::string::npos) << e.message;
  EXPECT_EQ(test::count_files(tmp.path), 0u);
}

TEST_F(ReceiverWire, UnsupportedVersionAndNonRequestFrames) {
  start();
  {
    Client c(rx->port());
    c.send(encode(Ack{"S", "a.txt", sha256("x"), AckStatus::Stored}));
    const ErrorReply e = c.error_reply();
    EXPECT_EQ(e.code, ErrorCode::UnknownType);
    EXPECT_EQ(e.offset, 5u);
  }
  Client c(rx->port());
  std::string f = encode(make_upload("S", "a.txt", "x"));
  f[4] = 7;
  c.send(f);
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::UnsupportedVersion);
  EXPECT_EQ(e.offset, 4u);
}

TEST_F(ReceiverWire, ValidatorRejectionIsAValidationError) {
  start(kDefaultMaxPayload,
        [](const std::string& name, std::string_view content) -> std::optional<std::string> {
          if (name.ends_with(".mrs") && !content.starts_with("mrs "))
            return name + ":1:1: expected 'mrs' header";
          return std::nullopt;
        });
  Client c(rx->port());
  c.send(encode(make_upload("S", "take.mrs", "junk")));
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::ValidationFailed);
  EXPECT_EQ(e.message, "take.mrs:1:1: expected 'mrs' header");
  c.send(encode(make_upload("S", "take.mrs", "mrs 1\n")));
  EXPECT_EQ(c.ack().status, AckStatus::Stored);
}

}  // namespace
}  // namespace wandrec::net
