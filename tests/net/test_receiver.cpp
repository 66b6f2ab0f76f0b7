// SPDX-License-Identifier: MIT
// The receiver over loopback with a raw client: every rejection arrives as
// an ERROR reply with its code and offset, nothing bad reaches the disk, and
// the connection survives errors in a frame body.
#include <gtest/gtest.h>

#include <asio/ssl.hpp>
#include <thread>

#include "daemon/net/protocol.hpp"
#include "net_test_util.hpp"

namespace wandrec::net {
namespace {
using asio::ip::tcp;
using test::read_file;
using test::ReceiverThread;
using test::TempDir;

// How a test client connects: over TLS with `tls` (empty cert_file: no
// client certificate; empty ca_file: the server is not checked) up to
// `max_version`, or in plaintext.
struct ClientSetup {
  TlsSettings tls = test::test_pki().wand("wand-a");
  int max_version = TLS1_3_VERSION;
};

asio::ssl::context client_context(const ClientSetup& c) {
  asio::ssl::context ctx(asio::ssl::context::tls_client);
  SSL_CTX_set_min_proto_version(ctx.native_handle(), TLS1_2_VERSION);
  SSL_CTX_set_max_proto_version(ctx.native_handle(), c.max_version);
  if (!c.tls.ca_file.empty()) {
    ctx.load_verify_file(c.tls.ca_file.string());
    ctx.set_verify_mode(asio::ssl::verify_peer);
  }
  if (!c.tls.cert_file.empty()) {
    ctx.use_certificate_chain_file(c.tls.cert_file.string());
    ctx.use_private_key_file(c.tls.key_file.string(), asio::ssl::context::pem);
  }
  return ctx;
}

// A blocking client (a missing reply is caught by the CTest timeout).
class Client {
 public:
  explicit Client(std::uint16_t port, const ClientSetup& setup = {})
      : ctx_(client_context(setup)), plain_(io_) {
    const tcp::endpoint ep(asio::ip::make_address("127.0.0.1"), port);
    if (setup.tls.insecure_plaintext) {
      plain_.connect(ep);
      return;
    }
    tls_.emplace(io_, ctx_);
    tls_->next_layer().connect(ep);
    tls_->handshake(asio::ssl::stream_base::client, handshake_error);
  }
  asio::error_code handshake_error;
  void send(const std::string& bytes) {
    if (tls_)
      asio::write(*tls_, asio::buffer(bytes));
    else
      asio::write(plain_, asio::buffer(bytes));
  }
  // Sends and reports an error instead of throwing.
  asio::error_code try_send(const std::string& bytes) {
    asio::error_code ec;
    if (tls_)
      asio::write(*tls_, asio::buffer(bytes), ec);
    else
      asio::write(plain_, asio::buffer(bytes), ec);
    return ec;
  }
  void shutdown_send() { lowest().shutdown(tcp::socket::shutdown_send); }
  tcp::socket& lowest() { return tls_ ? tls_->next_layer() : plain_; }
  // The next frame from the server; std::nullopt when the server closed.
  std::optional<Frame> reply() {
    std::string buf;
    for (;;) {
      auto r = decode_frame(buf, {});
      if (r.error) throw std::runtime_error("undecodable reply: " + r.error->message);
      if (r.frame) return r.frame;
      std::string chunk(r.needed - buf.size(), '\0');
      asio::error_code ec;
      const std::size_t n = tls_ ? asio::read(*tls_, asio::buffer(chunk), ec)
                                 : asio::read(plain_, asio::buffer(chunk), ec);
      if (closed(ec) && buf.empty() && n == 0) return std::nullopt;
      if (ec) throw std::runtime_error("reading the reply: " + ec.message());
      buf.append(chunk, 0, n);
    }
  }
  // Whether the server ends the connection without any reply.
  bool closed_without_reply() {
    std::string chunk(64, '\0');
    asio::error_code ec;
    const std::size_t n = tls_ ? asio::read(*tls_, asio::buffer(chunk), ec)
                               : asio::read(plain_, asio::buffer(chunk), ec);
    return n == 0 && ec;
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
  static bool closed(const asio::error_code& ec) {
    return ec == asio::error::eof || ec == asio::ssl::error::stream_truncated;
  }
  asio::io_context io_;
  asio::ssl::context ctx_;
  tcp::socket plain_;
  std::optional<asio::ssl::stream<tcp::socket>> tls_;
};

ClientSetup plaintext() {
  ClientSetup c;
  c.tls = {};
  c.tls.insecure_plaintext = true;
  return c;
}

struct ReceiverWire : ::testing::Test {
  TempDir tmp{"receiver"};
  std::filesystem::path dir = tmp.path / "in";
  std::mutex mutex;
  std::vector<RejectedEvent> rejections;
  std::unique_ptr<ReceiverThread> rx;

  // The files of wand-a, the test client's certificate.
  std::filesystem::path mine = dir / "wand-a";

  void start(std::uint64_t max_payload = kDefaultMaxPayload, Validator v = {},
             std::function<void(ReceiverConfig&)> adjust = {}) {
    ReceiverConfig cfg;
    cfg.dir = dir;
    cfg.max_payload = max_payload;
    cfg.validator = std::move(v);
    cfg.on_rejected = [this](const RejectedEvent& e) {
      std::lock_guard lock(mutex);
      rejections.push_back(e);
    };
    if (adjust) adjust(cfg);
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
  EXPECT_EQ(read_file(mine / "S1" / "take.json"), content);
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
  EXPECT_FALSE(std::filesystem::exists(mine / "S"));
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
  EXPECT_FALSE(std::filesystem::exists(mine / "S" / "a.txt"));
  c.send(encode(make_upload("S", "a.txt", "the content")));
  EXPECT_EQ(c.ack().status, AckStatus::Stored);
  EXPECT_EQ(read_file(mine / "S" / "a.txt"), "the content");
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
  start(kDefaultMaxPayload, {}, [](ReceiverConfig& c) { c.tls = plaintext().tls; });
  Client c(rx->port(), plaintext());
  const std::string f = encode(make_upload("S", "a.txt", test::pattern(1000, 2)));
  c.send(f.substr(0, 300));
  c.shutdown_send();
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::Malformed);
  EXPECT_EQ(e.offset, 300u);
  EXPECT_NE(e.message.find("300 of " + std::to_string(f.size())), std::string::npos) << e.message;
  EXPECT_EQ(test::count_files(tmp.path), 0u);
}

TEST_F(ReceiverWire, PlaintextClientsNamedByTheirHelloKeepTheirTakesApart) {
  start(kDefaultMaxPayload, {}, [](ReceiverConfig& c) { c.tls = plaintext().tls; });
  // the same session id and file name from two wands and from a client
  // that names nobody: three files, no conflict
  for (const std::string who : {"wand-a", "wand-b", ""}) {
    Client c(rx->port(), plaintext());
    if (!who.empty()) c.send(encode(Hello{who}));
    c.send(encode(make_upload("S", "take.mrs", "take of " + who)));
    EXPECT_EQ(c.ack().status, AckStatus::Stored) << who;
    c.send(encode(make_upload("S", "take.json", "json of " + who)));  // the name holds on
    EXPECT_EQ(c.ack().status, AckStatus::Stored) << who;
  }
  EXPECT_EQ(read_file(dir / "wand-a" / "S" / "take.mrs"), "take of wand-a");
  EXPECT_EQ(read_file(dir / "wand-b" / "S" / "take.mrs"), "take of wand-b");
  EXPECT_EQ(read_file(dir / "wand-b" / "S" / "take.json"), "json of wand-b");
  EXPECT_EQ(read_file(dir / kPlaintextClient / "S" / "take.mrs"), "take of ");
  EXPECT_EQ(test::count_files(dir), 6u);
  EXPECT_EQ(rejected_count(), 0u);
}

TEST_F(ReceiverWire, ARefusedHelloGetsItsErrorAndClosesTheConnection) {
  start(kDefaultMaxPayload, {}, [](ReceiverConfig& c) { c.tls = plaintext().tls; });
  {
    Client c(rx->port(), plaintext());
    c.send(encode(Hello{"a/b"}));
    const ErrorReply e = c.error_reply();
    EXPECT_EQ(e.code, ErrorCode::BadClient);
    EXPECT_EQ(e.offset, 18u);
    c.try_send(encode(make_upload("S", "take.mrs", "x")));
    EXPECT_FALSE(c.reply().has_value());  // closed: nothing after the refusal is stored
  }
  {
    Client c(rx->port(), plaintext());  // a HELLO after the first frame
    c.send(encode(make_upload("S", "a.mrs", "x")));
    EXPECT_EQ(c.ack().status, AckStatus::Stored);
    c.send(encode(Hello{"wand-b"}));
    const ErrorReply e = c.error_reply();
    EXPECT_EQ(e.code, ErrorCode::UnknownType);
    EXPECT_EQ(e.offset, 5u);
    EXPECT_NE(e.message.find("first frame"), std::string::npos) << e.message;
    c.try_send(encode(make_upload("S", "b.mrs", "x")));
    EXPECT_FALSE(c.reply().has_value());
  }
  EXPECT_EQ(test::count_files(dir), 1u);
  EXPECT_TRUE(std::filesystem::exists(dir / kPlaintextClient / "S" / "a.mrs"));
  EXPECT_EQ(rejected_count(), 2u);
}

TEST_F(ReceiverWire, OverTlsTheCertificateNamesTheClientNotAHello) {
  start();
  Client c(rx->port());
  c.send(encode(Hello{"wand-b"}));
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::UnknownType);
  EXPECT_EQ(e.offset, 5u);
  EXPECT_NE(e.message.find("TLS"), std::string::npos) << e.message;
  c.try_send(encode(make_upload("S", "take.mrs", "x")));
  EXPECT_FALSE(c.reply().has_value());
  EXPECT_EQ(test::count_files(dir), 0u);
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

// A refused client: no ACK arrives, nothing is stored, the receiver
// counts one refused handshake.
void expect_refused(ReceiverWire& w, Client& c) {
  if (!c.handshake_error) {
    c.try_send(encode(make_upload("S", "take.mrs", "squatted")));
    EXPECT_ANY_THROW(c.ack());
  }
  ASSERT_TRUE(test::wait_until([&] { return w.rx->stats().refused_tls == 1; }));
  EXPECT_EQ(test::count_files(w.dir), 0u);
}

TEST_F(ReceiverWire, APlaintextClientIsRefused) {
  start();
  Client c(rx->port(), plaintext());
  c.send(encode(make_upload("S", "take.mrs", "squatted")));
  EXPECT_TRUE(c.closed_without_reply());
  ASSERT_TRUE(test::wait_until([&] { return rx->stats().refused_tls == 1; }));
  EXPECT_EQ(test::count_files(dir), 0u);
}

TEST_F(ReceiverWire, AClientWithoutACertificateIsRefused) {
  start();
  ClientSetup setup;
  setup.tls.cert_file.clear();
  Client c(rx->port(), setup);
  expect_refused(*this, c);
}

TEST_F(ReceiverWire, AClientCertificateFromAnotherCaIsRefused) {
  start();
  ClientSetup setup;
  setup.tls = test::foreign_pki().wand("wand-a");
  setup.tls.ca_file = test::test_pki().wand("wand-a").ca_file;  // it trusts our receiver
  Client c(rx->port(), setup);
  expect_refused(*this, c);
}

TEST_F(ReceiverWire, TlsBelowVersion13IsRefused) {
  start();
  ClientSetup setup;
  setup.max_version = TLS1_2_VERSION;
  Client c(rx->port(), setup);
  EXPECT_TRUE(c.handshake_error);
  ASSERT_TRUE(test::wait_until([&] { return rx->stats().refused_tls == 1; }));
}

TEST_F(ReceiverWire, EachClientWritesOnlyUnderItsOwnName) {
  start();
  Client a(rx->port());
  a.send(encode(make_upload("S1", "take.mrs", "the real take")));
  EXPECT_EQ(a.ack().status, AckStatus::Stored);
  // wand-b uses the same session id and name: it gets its own copy and
  // cannot touch wand-a's.
  ClientSetup b_setup;
  b_setup.tls = test::test_pki().wand("wand-b");
  Client b(rx->port(), b_setup);
  b.send(encode(make_upload("S1", "take.mrs", "a squatter's take")));
  EXPECT_EQ(b.ack().status, AckStatus::Stored);
  EXPECT_EQ(read_file(dir / "wand-a" / "S1" / "take.mrs"), "the real take");
  EXPECT_EQ(read_file(dir / "wand-b" / "S1" / "take.mrs"), "a squatter's take");
  // wand-a's resend is still acked as already stored.
  a.send(encode(make_upload("S1", "take.mrs", "the real take")));
  EXPECT_EQ(a.ack().status, AckStatus::AlreadyStored);
  EXPECT_EQ(test::count_files(dir), 2u);
}

TEST(ReceiverConfigCheck, PlaintextIsRefusedOffLoopback) {
  TempDir tmp("receiver");
  asio::io_context io;
  ReceiverConfig cfg;
  cfg.dir = tmp.path;
  cfg.host = "0.0.0.0";
  cfg.tls.insecure_plaintext = true;
  EXPECT_THROW(Receiver(io, cfg), std::runtime_error);
  cfg.host = "127.0.0.1";
  EXPECT_NO_THROW(Receiver(io, cfg));
}

TEST_F(ReceiverWire, TheLargestMaxSizeStillAcceptsSmallFiles) {
  start(~0ull);
  Client c(rx->port());
  c.send(encode(make_upload("S", "a.bin", test::pattern(300, 3))));
  EXPECT_EQ(c.ack().status, AckStatus::Stored);
  EXPECT_EQ(read_file(mine / "S" / "a.bin"), test::pattern(300, 3));
}

TEST_F(ReceiverWire, APayloadIsStreamedToDiskNotHeldInMemory) {
  start();
  Client c(rx->port());
  const std::string frame = encode(make_upload("S", "big.bin", test::pattern(4 << 20, 6)));
  c.send(frame.substr(0, frame.size() / 2));
  // Half the frame is there: it is already on disk in the temporary file.
  ASSERT_TRUE(test::wait_until([&] {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir / ".incoming", ec))
      if (e.file_size(ec) > (1u << 20)) return true;
    return false;
  }));
  c.send(frame.substr(frame.size() / 2));
  EXPECT_EQ(c.ack().status, AckStatus::Stored);
  EXPECT_EQ(test::count_files(dir), 1u);
  EXPECT_TRUE(std::filesystem::is_empty(dir / ".incoming"));
}

TEST_F(ReceiverWire, ABodyErrorInAStreamedFrameKeepsTheConnectionInStep) {
  start();
  Client c(rx->port());
  // payload size too large for the body length: malformed, body skipped.
  std::string f = encode(make_upload("S", "a.bin", test::pattern(100000, 1)));
  const std::size_t size_at = 16 + 1 + 1 + 1 + 5;
  f[size_at + 5] = static_cast<char>(f[size_at + 5] + 1);
  c.send(f);
  const ErrorReply e = c.error_reply();
  EXPECT_EQ(e.code, ErrorCode::Malformed);
  EXPECT_EQ(e.offset, size_at);
  c.send(encode(make_upload("S", "b.txt", "next")));
  EXPECT_EQ(c.ack().status, AckStatus::Stored);
}

TEST_F(ReceiverWire, TricklingBytesDoNotExtendTheFrameDeadline) {
  start(kDefaultMaxPayload, {}, [](ReceiverConfig& c) {
    c.io_timeout = std::chrono::milliseconds(400);
    c.idle_timeout = std::chrono::milliseconds(5000);
  });
  Client c(rx->port());
  const std::string f = encode(make_upload("S", "a.txt", "slow"));
  const auto t0 = std::chrono::steady_clock::now();
  // One byte every 50 ms: each gap is far below the limit, the frame is not.
  for (std::size_t i = 0; i < f.size() && !c.try_send(f.substr(i, 1)); ++i) {
    if (rx->stats().timed_out > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_TRUE(test::wait_until([&] { return rx->stats().timed_out == 1; }));
  const auto held = std::chrono::steady_clock::now() - t0;
  EXPECT_LT(held, std::chrono::milliseconds(1500));
  EXPECT_EQ(test::count_files(dir), 0u);
}

TEST_F(ReceiverWire, AConnectionEndsAtItsAbsoluteDeadlineEvenWhileBusy) {
  start(kDefaultMaxPayload, {},
        [](ReceiverConfig& c) { c.connection_timeout = std::chrono::milliseconds(600); });
  Client c(rx->port());
  const auto t0 = std::chrono::steady_clock::now();
  int acked = 0;
  for (int i = 0; i < 1000; ++i) {
    if (c.try_send(encode(make_upload("S", "f" + std::to_string(i) + ".txt", "x")))) break;
    try {
      c.ack();
      ++acked;
    } catch (const std::exception&) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const auto held = std::chrono::steady_clock::now() - t0;
  EXPECT_GE(acked, 5);
  EXPECT_LT(acked, 1000);
  EXPECT_LT(held, std::chrono::milliseconds(2000));
}

TEST_F(ReceiverWire, ConnectionsAboveTheCapAreClosedAtOnce) {
  start(kDefaultMaxPayload, {}, [](ReceiverConfig& c) { c.max_connections = 2; });
  auto a = std::make_unique<Client>(rx->port());
  Client b(rx->port());
  a->send(encode(make_upload("S", "a.txt", "a")));
  EXPECT_EQ(a->ack().status, AckStatus::Stored);
  b.send(encode(make_upload("S", "b.txt", "b")));
  EXPECT_EQ(b.ack().status, AckStatus::Stored);
  {
    Client third(rx->port());
    if (!third.handshake_error) {
      third.try_send(encode(make_upload("S", "c.txt", "c")));
      EXPECT_ANY_THROW(third.ack());
    }
  }
  EXPECT_EQ(rx->stats().over_limit, 1u);
  a.reset();  // a slot frees up
  ASSERT_TRUE(test::wait_until([&] {
    Client d(rx->port());
    if (d.handshake_error || d.try_send(encode(make_upload("S", "d.txt", "d")))) return false;
    try {
      return d.ack().status == AckStatus::Stored;
    } catch (const std::exception&) {
      return false;
    }
  }));
  EXPECT_FALSE(std::filesystem::exists(mine / "S" / "c.txt"));
}

}  // namespace
}  // namespace wandrec::net
