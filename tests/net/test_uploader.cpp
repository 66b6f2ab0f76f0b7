// SPDX-License-Identifier: MIT
// The uploader against the reference receiver over loopback: everything
// arrives byte-identical and once, across a receiver that is down at start,
// dies mid-transfer, or stores and drops the connection before acking.
#include <gtest/gtest.h>

#include <asio/ssl.hpp>
#include <atomic>
#include <condition_variable>

#include "daemon/net/uploader.hpp"
#include "net_test_util.hpp"

namespace wandrec::net {
namespace {
using asio::ip::tcp;
using std::chrono::milliseconds;
using test::read_file;
using test::ReceiverThread;
using test::TempDir;
using test::wait_until;

// Records what the receiver stored (thread-safe).
struct StoreLog {
  std::mutex mutex;
  std::vector<StoredEvent> events;
  void add(const StoredEvent& e) {
    std::lock_guard lock(mutex);
    events.push_back(e);
  }
  std::size_t fresh() {
    std::lock_guard lock(mutex);
    std::size_t n = 0;
    for (const auto& e : events) n += e.duplicate ? 0 : 1;
    return n;
  }
  std::size_t total() {
    std::lock_guard lock(mutex);
    return events.size();
  }
};

UploaderConfig fast_config(std::uint16_t port) {
  UploaderConfig c;
  c.port = port;
  c.backoff = BackoffParams{milliseconds(10), 2.0, milliseconds(100), 0.5};
  c.connect_timeout = milliseconds(2000);
  c.io_timeout = milliseconds(5000);
  c.poll_interval = milliseconds(50);
  c.seed = 7;
  c.tls = test::test_pki().wand("wand-a");
  return c;
}

// The same without TLS, for tests whose fake server speaks raw frames.
UploaderConfig plaintext_config(std::uint16_t port) {
  UploaderConfig c = fast_config(port);
  c.tls = {};
  c.tls.insecure_plaintext = true;
  return c;
}

ReceiverConfig receiver_config(const std::filesystem::path& dir, std::uint16_t port,
                               StoreLog& log) {
  ReceiverConfig c;
  c.port = port;
  c.dir = dir;
  c.on_stored = [&log](const StoredEvent& e) { log.add(e); };
  return c;
}

TEST(Uploader, SendsEveryJobByteIdenticalAndEmptiesTheOutbox) {
  TempDir tmp("upload");
  StoreLog log;
  ReceiverThread rx(receiver_config(tmp.path / "in", 0, log));
  Outbox box(tmp.path / "outbox");
  const std::string big = test::pattern(300000, 5);
  box.enqueue_content("S1", "take.mrs", "mrs script\n");
  box.enqueue_content("S1", "take.bin", big);
  box.enqueue_content("S2", "take.mrs", "another\n");

  std::mutex m;
  std::uint64_t last_sent = 0, last_total = 0, calls = 0;
  auto cfg = fast_config(rx.port());
  cfg.chunk_size = 32 * 1024;
  cfg.progress = [&](const Job& j, std::uint64_t sent, std::uint64_t total) {
    if (j.name != "take.bin") return;
    std::lock_guard lock(m);
    EXPECT_GT(sent, last_sent);
    last_sent = sent;
    last_total = total;
    ++calls;
  };
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 3; }));
  up.stop();

  EXPECT_EQ(box.pending_count(), 0u);
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S1" / "take.mrs"), "mrs script\n");
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S1" / "take.bin"), big);
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S2" / "take.mrs"), "another\n");
  EXPECT_EQ(log.fresh(), 3u);
  const std::uint64_t frame = kHeaderSize + upload_body_length(2, 8, big.size());
  EXPECT_EQ(last_total, frame);
  EXPECT_EQ(last_sent, frame);
  EXPECT_EQ(calls, (frame + cfg.chunk_size - 1) / cfg.chunk_size);
  const auto st = up.status();
  EXPECT_FALSE(st.running);
  EXPECT_EQ(st.failed, 0u);
  EXPECT_EQ(st.attempt, 0u);
}

TEST(Uploader, ReceiverDownAtStartThenUpLater) {
  TempDir tmp("upload");
  const std::uint16_t port = test::free_port();
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", "script");
  box.enqueue_content("S", "take.json", "{}");
  Uploader up(box, fast_config(port));
  up.start();
  // Several refused connections, each followed by a backoff; nothing lost.
  ASSERT_TRUE(wait_until([&] { return up.status().attempt >= 3; }));
  EXPECT_EQ(box.pending_count(), 2u);
  EXPECT_NE(up.status().last_error.find("cannot connect"), std::string::npos)
      << up.status().last_error;
  EXPECT_FALSE(up.status().connected);

  StoreLog log;
  ReceiverThread rx(receiver_config(tmp.path / "in", port, log));
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 2; }));
  up.stop();
  EXPECT_EQ(box.pending_count(), 0u);
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "take.mrs"), "script");
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "take.json"), "{}");
  EXPECT_EQ(log.fresh(), 2u);
  EXPECT_EQ(up.status().attempt, 0u);
}

TEST(Uploader, ReceiverKilledMidTransferIsResentAndStoredOnce) {
  TempDir tmp("upload");
  const std::string content = test::pattern(2 << 20, 11);  // 2 MiB
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.bin", content);

  // A receiver that dies after 100 kB of the frame: socket and listener gone.
  asio::io_context io;
  tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  const std::uint16_t port = acceptor.local_endpoint().port();
  Uploader up(box, plaintext_config(port));
  up.start();
  {
    tcp::socket s = acceptor.accept();
    std::string buf(100000, '\0');
    asio::read(s, asio::buffer(buf));
    EXPECT_EQ(buf.substr(0, 4), "WRUP");
    s.set_option(asio::socket_base::linger(true, 0));  // reset, like a killed process
    s.close();
    acceptor.close();
  }
  ASSERT_TRUE(wait_until([&] { return up.status().attempt >= 1; }));
  EXPECT_EQ(box.pending_count(), 1u);

  StoreLog log;
  auto rcfg = receiver_config(tmp.path / "in", port, log);
  rcfg.tls.insecure_plaintext = true;
  ReceiverThread rx(rcfg);
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1; }));
  up.stop();
  EXPECT_EQ(box.pending_count(), 0u);
  EXPECT_EQ(log.total(), 1u);
  EXPECT_EQ(test::count_files(tmp.path / "in"), 1u);
  EXPECT_EQ(read_file(tmp.path / "in" / kPlaintextClient / "S" / "take.bin"), content);
}

TEST(Uploader, TwoPlaintextWandsStoreTheSameTakeNamesUnderTheirOwnNames) {
  TempDir tmp("upload");
  StoreLog log;
  auto rcfg = receiver_config(tmp.path / "in", 0, log);
  rcfg.tls.insecure_plaintext = true;
  ReceiverThread rx(rcfg);
  for (const char* wand : {"wand-a", "wand-b"}) {
    Outbox box(tmp.path / ("outbox-" + std::string(wand)));
    box.enqueue_content("S", "take.mrs", std::string("take of ") + wand);
    auto cfg = plaintext_config(rx.port());
    cfg.client = wand;
    Uploader up(box, cfg);
    up.start();
    ASSERT_TRUE(wait_until([&] { return up.status().acked == 1; })) << up.status().last_error;
    up.stop();
    EXPECT_EQ(up.status().failed, 0u);
  }
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "take.mrs"), "take of wand-a");
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-b" / "S" / "take.mrs"), "take of wand-b");
  EXPECT_EQ(test::count_files(tmp.path / "in"), 2u);
  EXPECT_EQ(log.fresh(), 2u);
}

TEST(Uploader, ARefusedClientNameKeepsTheTakeQueued) {
  TempDir tmp("upload");
  StoreLog log;
  auto rcfg = receiver_config(tmp.path / "in", 0, log);
  rcfg.tls.insecure_plaintext = true;
  ReceiverThread rx(rcfg);
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", "x");
  auto cfg = plaintext_config(rx.port());
  cfg.client = "no/such";  // what a receiver refuses; the daemon's config never lets it through
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().attempt >= 2; }));
  up.stop();
  EXPECT_EQ(up.status().failed, 0u);
  EXPECT_EQ(box.pending_count(), 1u);
  EXPECT_NE(up.status().last_error.find("bad-client"), std::string::npos) << up.status().last_error;
  EXPECT_EQ(test::count_files(tmp.path / "in"), 0u);
}

TEST(Uploader, LostAckIsResentAndStoredOnce) {
  TempDir tmp("upload");
  StoreLog log;
  auto rcfg = receiver_config(tmp.path / "in", 0, log);
  std::atomic<int> drops{1};
  rcfg.before_ack = [&](const StoredEvent&) { return drops-- <= 0; };
  ReceiverThread rx(rcfg);
  Outbox box(tmp.path / "outbox");
  const std::string content = test::pattern(50000, 4);
  box.enqueue_content("S", "take.mrs", content);
  Uploader up(box, fast_config(rx.port()));
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1; }));
  up.stop();
  EXPECT_EQ(box.pending_count(), 0u);
  ASSERT_EQ(log.total(), 2u);  // stored, then the resend found it stored
  EXPECT_EQ(log.fresh(), 1u);
  EXPECT_EQ(test::count_files(tmp.path / "in"), 1u);
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "take.mrs"), content);
  EXPECT_NE(up.status().last_error.find("connection lost"), std::string::npos)
      << up.status().last_error;
}

TEST(Uploader, AJobStaysUntilItsAckArrivesEvenAcrossRestarts) {
  TempDir tmp("upload");
  StoreLog log;
  auto rcfg = receiver_config(tmp.path / "in", 0, log);
  std::atomic<bool> ack{false};
  rcfg.before_ack = [&](const StoredEvent&) { return ack.load(); };
  ReceiverThread rx(rcfg);
  {
    Outbox box(tmp.path / "outbox");
    box.enqueue_content("S", "take.mrs", "script");
    Uploader up(box, fast_config(rx.port()));
    up.start();
    ASSERT_TRUE(wait_until([&] { return log.total() >= 3; }));  // three unacked sends
    up.stop();
    EXPECT_EQ(box.pending_count(), 1u);
  }
  // A new process (new Outbox and Uploader) finds the job and finishes it.
  ack = true;
  Outbox box(tmp.path / "outbox");
  ASSERT_EQ(box.pending_count(), 1u);
  Uploader up(box, fast_config(rx.port()));
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1; }));
  up.stop();
  EXPECT_EQ(box.pending_count(), 0u);
  EXPECT_EQ(log.fresh(), 1u);
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "take.mrs"), "script");
}

TEST(Uploader, PermanentRejectionMovesTheJobToFailedAndGoesOn) {
  TempDir tmp("upload");
  StoreLog log;
  auto rcfg = receiver_config(tmp.path / "in", 0, log);
  rcfg.validator = [](const std::string& name, std::string_view) -> std::optional<std::string> {
    if (name == "bad.mrs") return "bad.mrs:3:7: unknown statement";
    return std::nullopt;
  };
  ReceiverThread rx(rcfg);
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "bad.mrs", "junk");
  box.enqueue_content("S", "good.mrs", "fine");
  std::mutex m;
  std::vector<ErrorReply> rejected;
  auto cfg = fast_config(rx.port());
  cfg.on_failed = [&](const Job&, const ErrorReply& e) {
    std::lock_guard lock(m);
    rejected.push_back(e);
  };
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1 && up.status().failed == 1; }));
  up.stop();
  EXPECT_EQ(box.pending_count(), 0u);
  const auto failed = box.failed();
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].name, "bad.mrs");
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].code, ErrorCode::ValidationFailed);
  EXPECT_EQ(rejected[0].message, "bad.mrs:3:7: unknown statement");
  EXPECT_EQ(
      read_file(tmp.path / "outbox" / "failed" / ("reason+" + failed[0].path.filename().string())),
      "validation-failed: bad.mrs:3:7: unknown statement\n");
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "good.mrs"), "fine");
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "in" / "wand-a" / "S" / "bad.mrs"));
}

TEST(Uploader, AFileAboveTheReceiversLimitFailsInsteadOfRetryingForever) {
  TempDir tmp("upload");
  StoreLog log;
  auto rcfg = receiver_config(tmp.path / "in", 0, log);
  rcfg.max_payload = 1000;
  ReceiverThread rx(rcfg);
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "huge.bin", test::pattern(3 << 20, 8));  // 3 MiB
  box.enqueue_content("S", "small.txt", "ok");
  std::vector<ErrorReply> rejected;
  auto cfg = fast_config(rx.port());
  cfg.on_failed = [&](const Job&, const ErrorReply& e) { rejected.push_back(e); };
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().failed == 1 && up.status().acked == 1; }));
  up.stop();
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].code, ErrorCode::SizeTooLarge);
  EXPECT_EQ(rejected[0].offset, 8u);
  EXPECT_EQ(box.failed().size(), 1u);
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "small.txt"), "ok");
  EXPECT_EQ(log.total(), 1u);
}

TEST(Uploader, ConflictingContentIsNotOverwritten) {
  TempDir tmp("upload");
  StoreLog log;
  ReceiverThread rx(receiver_config(tmp.path / "in", 0, log));
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", "first");
  Uploader up(box, fast_config(rx.port()));
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1; }));
  box.enqueue_content("S", "take.mrs", "second");
  up.notify();
  ASSERT_TRUE(wait_until([&] { return up.status().failed == 1; }));
  up.stop();
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "take.mrs"), "first");
  EXPECT_NE(up.status().last_error.find("conflict"), std::string::npos) << up.status().last_error;
}

TEST(Uploader, StopIsCleanWhileWaitingForAnAck) {
  TempDir tmp("upload");
  // A server that accepts and reads but never answers.
  asio::io_context io;
  tcp::acceptor acceptor(io, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", "script");
  auto cfg = plaintext_config(acceptor.local_endpoint().port());
  cfg.io_timeout = milliseconds(60000);
  Uploader up(box, cfg);
  up.start();
  tcp::socket s = acceptor.accept();
  std::string buf(kHeaderSize, '\0');
  asio::read(s, asio::buffer(buf));
  ASSERT_TRUE(wait_until([&] { return up.status().connected; }));
  up.stop();  // returns without waiting for the 60 s timeout
  EXPECT_FALSE(up.status().running);
  EXPECT_EQ(box.pending_count(), 1u);
}

// A TLS server that presents `files` (any certificate), takes any client and
// counts the bytes it receives after a handshake: what a lying server gets.
class FakeTlsServer {
 public:
  explicit FakeTlsServer(const TlsSettings& files)
      : ctx_(asio::ssl::context::tls_server),
        acceptor_(io_, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0)) {
    ctx_.use_certificate_chain_file(files.cert_file.string());
    ctx_.use_private_key_file(files.key_file.string(), asio::ssl::context::pem);
    ctx_.set_verify_mode(asio::ssl::verify_none);
    accept();
    thread_ = std::thread([this] { io_.run(); });
  }
  ~FakeTlsServer() {
    io_.stop();
    thread_.join();
  }
  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  std::atomic<int> connections{0};
  std::atomic<int> handshakes{0};
  std::atomic<std::size_t> bytes{0};

 private:
  using Stream = asio::ssl::stream<tcp::socket>;
  void accept() {
    acceptor_.async_accept([this](asio::error_code ec, tcp::socket s) {
      if (ec) return;
      ++connections;
      auto st = std::make_shared<Stream>(std::move(s), ctx_);
      st->async_handshake(asio::ssl::stream_base::server, [this, st](asio::error_code hec) {
        if (hec) return;
        ++handshakes;
        read(st);
      });
      accept();
    });
  }
  void read(const std::shared_ptr<Stream>& st) {
    auto buf = std::make_shared<std::array<char, 4096>>();
    st->async_read_some(asio::buffer(*buf), [this, st, buf](asio::error_code ec, std::size_t n) {
      bytes += n;
      if (!ec) read(st);
    });
  }
  asio::io_context io_;
  asio::ssl::context ctx_;
  tcp::acceptor acceptor_;
  std::thread thread_;
};

// The uploader against `server` until it failed `attempts` times; the job
// must still be pending and the server must have received nothing.
void expect_nothing_sent(FakeTlsServer& server, const std::string& expected_error) {
  TempDir tmp("upload");
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", "the take");
  Uploader up(box, fast_config(server.port()));
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().attempt >= 3; }));
  up.stop();
  EXPECT_GE(server.connections.load(), 3);
  EXPECT_EQ(server.bytes.load(), 0u);
  EXPECT_EQ(up.status().acked, 0u);
  EXPECT_EQ(box.pending_count(), 1u);
  EXPECT_NE(up.status().last_error.find(expected_error), std::string::npos)
      << up.status().last_error;
}

TEST(UploaderTls, AServerWithACertificateFromAnotherCaGetsNothing) {
  FakeTlsServer server(test::foreign_pki().receiver());
  expect_nothing_sent(server, "certificate verify failed");
}

TEST(UploaderTls, AWandsCertificateCannotPoseAsTheReceiver) {
  // Signed by the right CA, but made for a client (clientAuth), not a server.
  FakeTlsServer server(test::test_pki().wand("wand-b"));
  expect_nothing_sent(server, "unsuitable certificate purpose");
}

TEST(UploaderTls, TheReceiversCertificateMustNameTheAddressDialled) {
  // The receiver's certificate names localhost, 127.0.0.1 and ::1 only.
  TempDir tmp("upload");
  StoreLog log;
  auto rcfg = receiver_config(tmp.path / "in", 0, log);
  rcfg.host = "127.0.0.2";
  ReceiverThread rx(rcfg);
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", "the take");
  auto cfg = fast_config(rx.port());
  cfg.host = "127.0.0.2";
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().attempt >= 2; }));
  up.stop();
  EXPECT_EQ(log.total(), 0u);
  EXPECT_EQ(box.pending_count(), 1u);
  EXPECT_NE(up.status().last_error.find("IP address mismatch"), std::string::npos)
      << up.status().last_error;
}

TEST(UploaderTls, PlaintextIsRefusedForANonLoopbackServer) {
  TempDir tmp("upload");
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", "the take");
  auto cfg = plaintext_config(9);
  cfg.host = "192.0.2.1";
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().attempt >= 1; }));
  up.stop();
  EXPECT_NE(up.status().last_error.find("loopback"), std::string::npos) << up.status().last_error;
  EXPECT_EQ(box.pending_count(), 1u);
}

TEST(Uploader, AQueuedJobWithOneFlippedBitIsNotSent) {
  TempDir tmp("upload");
  StoreLog log;
  ReceiverThread rx(receiver_config(tmp.path / "in", 0, log));
  Outbox box(tmp.path / "outbox");
  const std::string content = test::pattern(10000, 12);
  const Job bad = box.enqueue_content("S", "take.mrs", content);
  box.enqueue_content("S", "take.json", "{}");
  std::string file = read_file(bad.path);
  file[file.size() - 5000] = static_cast<char>(file[file.size() - 5000] ^ 0x01);
  test::write_file(bad.path, file);
  std::vector<ErrorReply> failed;
  auto cfg = fast_config(rx.port());
  cfg.on_failed = [&](const Job&, const ErrorReply& e) { failed.push_back(e); };
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1 && up.status().corrupt == 1; }));
  up.stop();
  EXPECT_EQ(up.status().failed, 1u);
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].name, "take.mrs");
  EXPECT_NE(failed[0].message.find("corrupt"), std::string::npos) << failed[0].message;
  EXPECT_EQ(log.total(), 1u);  // only the good file reached the receiver
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "in" / "wand-a" / "S" / "take.mrs"));
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "take.json"), "{}");
  ASSERT_EQ(box.failed().size(), 1u);
  EXPECT_EQ(box.pending_count(), 0u);
}

}  // namespace
}  // namespace wandrec::net
