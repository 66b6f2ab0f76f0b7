// SPDX-License-Identifier: MIT
// The uploader against a lying server: a test double that reads every
// upload whole and answers it wrongly (an ack for another session, name or
// hash, an error reply, a connection dropped before or in the middle of the
// ack, the ack sent twice). In every case the take stays queued, is never
// reported acked, and is sent again; an honest receiver started afterwards
// on the same port then stores it exactly once. Every case runs in
// plaintext and over mutual TLS (the double then presents the receiver's
// certificate and demands the wand's, like the real receiver).
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <asio/ssl.hpp>
#include <atomic>
#include <mutex>
#include <optional>
#include <thread>

#include "daemon/net/tls_context.hpp"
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

// Where an upload came in: the connection (1, 2, ...) and its place on it.
struct Seen {
  int connection = 0;
  int on_connection = 0;  // 1 = the first upload of that connection
};

// What the double does with an upload it has read whole.
struct Lie {
  std::string reply;  // bytes written back, a whole frame, several or a part of one
  enum class End {
    Keep,   // read the next upload on this connection
    Close,  // close cleanly (TLS: close_notify first)
    Reset,  // abort: TCP reset, no close_notify
  } end = End::Keep;
};
using LieFn = std::function<Lie(const Upload&, const Seen&)>;

std::string ack_bytes(const Upload& u) {
  return encode(Frame{Ack{u.session_id, u.name, u.sha256, AckStatus::Stored}});
}

// The lying server: one connection at a time on its own thread, blocking
// I/O; with `tls` it presents the test PKI's receiver certificate and
// requires a client certificate from the same CA.
class LyingServer {
 public:
  LyingServer(bool tls, LieFn lie)
      : lie_(std::move(lie)),
        acceptor_(io_, tcp::endpoint(asio::ip::make_address("127.0.0.1"), 0)) {
    if (tls) ssl_.emplace(make_server_context(test::test_pki().receiver()));
    thread_ = std::thread([this] { serve(); });
  }
  ~LyingServer() {
    stop_ = true;
    {
      std::lock_guard lock(mutex_);
      if (current_ >= 0) ::shutdown(current_, SHUT_RDWR);  // unblocks a read
    }
    asio::error_code ec;
    tcp::socket wake(io_);  // unblocks accept()
    wake.connect(acceptor_.local_endpoint(), ec);
    thread_.join();
  }
  LyingServer(const LyingServer&) = delete;
  LyingServer& operator=(const LyingServer&) = delete;

  std::uint16_t port() const { return acceptor_.local_endpoint().port(); }
  // Names ("session/name") of the uploads read whole, in order.
  std::vector<std::string> uploads() const {
    std::lock_guard lock(mutex_);
    return uploads_;
  }
  std::size_t upload_count() const { return uploads().size(); }
  // Uploads whose payload did not match their own hash (the uploader's fault).
  int damaged() const { return damaged_; }

 private:
  template <class Stream>
  std::optional<Upload> read_upload(Stream& s) {
    asio::error_code ec;
    std::string bytes(kHeaderSize, '\0');
    asio::read(s, asio::buffer(bytes), ec);
    if (ec) return std::nullopt;
    const HeaderResult h = decode_header(bytes, Limits{});
    if (!h.header) return std::nullopt;
    std::string body(static_cast<std::size_t>(h.header->body_length), '\0');
    asio::read(s, asio::buffer(body), ec);
    if (ec) return std::nullopt;
    DecodeResult d = decode_frame(bytes + body, Limits{});
    if (!d.frame || !std::holds_alternative<Upload>(*d.frame)) return std::nullopt;
    return std::get<Upload>(std::move(*d.frame));
  }

  template <class Stream>
  void converse(Stream& s, int connection) {
    for (int n = 1; !stop_; ++n) {
      std::optional<Upload> up = read_upload(s);
      if (!up) return;
      if (sha256(up->payload) != up->sha256) ++damaged_;
      {
        std::lock_guard lock(mutex_);
        uploads_.push_back(up->session_id + "/" + up->name);
      }
      const Lie lie = lie_(*up, Seen{connection, n});
      asio::error_code ec;
      if (!lie.reply.empty()) asio::write(s, asio::buffer(lie.reply), ec);
      if (ec) return;
      if (lie.end == Lie::End::Reset) {
        auto& sock = s.lowest_layer();
        sock.set_option(asio::socket_base::linger(true, 0), ec);
        sock.close(ec);
        return;
      }
      if (lie.end == Lie::End::Close) {
        if constexpr (!std::is_same_v<Stream, tcp::socket>) s.shutdown(ec);  // close_notify
        s.lowest_layer().shutdown(tcp::socket::shutdown_both, ec);
        return;
      }
    }
  }

  void serve() {
    for (int connection = 1; !stop_; ++connection) {
      asio::error_code ec;
      tcp::socket sock(io_);
      acceptor_.accept(sock, ec);
      if (ec || stop_) return;
      {
        std::lock_guard lock(mutex_);
        current_ = sock.native_handle();
      }
      if (ssl_) {
        asio::ssl::stream<tcp::socket&> tls(sock, *ssl_);
        tls.handshake(asio::ssl::stream_base::server, ec);
        if (!ec) converse(tls, connection);
      } else {
        converse(sock, connection);
      }
      std::lock_guard lock(mutex_);
      current_ = -1;
    }
  }

  LieFn lie_;
  asio::io_context io_;
  std::optional<asio::ssl::context> ssl_;
  tcp::acceptor acceptor_;
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;
  int current_ = -1;  // the connection being served, for the destructor
  std::vector<std::string> uploads_;
  std::atomic<int> damaged_{0};
  std::thread thread_;
};

UploaderConfig uploader_config(bool tls, std::uint16_t port) {
  UploaderConfig c;
  c.port = port;
  c.backoff = BackoffParams{milliseconds(10), 2.0, milliseconds(100), 0.5};
  c.connect_timeout = milliseconds(2000);
  c.io_timeout = milliseconds(5000);
  c.poll_interval = milliseconds(50);
  c.seed = 7;
  if (tls)
    c.tls = test::test_pki().wand("wand-a");
  else
    c.tls.insecure_plaintext = true;
  return c;
}

// The names on_acked and on_failed were called with (thread-safe).
struct Calls {
  std::mutex mutex;
  std::vector<std::string> acked, failed;
  std::size_t count(const std::vector<std::string>& v, const std::string& what) {
    std::lock_guard lock(mutex);
    return static_cast<std::size_t>(std::count(v.begin(), v.end(), what));
  }
  // uploader_config() with callbacks that record into this.
  UploaderConfig config(bool tls, std::uint16_t port) {
    UploaderConfig c = uploader_config(tls, port);
    const auto record = [this](std::vector<std::string>& into, const Job& j) {
      std::lock_guard lock(mutex);
      into.push_back(j.session_id + "/" + j.name);
    };
    c.on_acked = [this, record](const Job& j, const Ack&) { record(acked, j); };
    c.on_failed = [this, record](const Job& j, const ErrorReply&) { record(failed, j); };
    return c;
  }
};

// The reference receiver on `port`, storing below `dir`, counting in
// `stored` what it stored and in `fresh` what it had not stored before.
ReceiverConfig honest_config(bool tls, std::uint16_t port, const std::filesystem::path& dir,
                             std::atomic<int>& stored, std::atomic<int>& fresh) {
  ReceiverConfig c;
  c.port = port;
  c.dir = dir;
  c.tls.insecure_plaintext = !tls;  // with TLS, ReceiverThread uses the test PKI
  c.on_stored = [&stored, &fresh](const StoredEvent& e) {
    ++stored;
    if (!e.duplicate) ++fresh;
  };
  return c;
}

struct Case {
  std::string what;
  LieFn lie;
  std::string error;  // part of the uploader's last_error while it is lied to
};

const std::string kContent = "the take's script\n";

// One take "S/take.mrs" against the liar until it has read the upload three
// times, then against an honest receiver on the same port.
void run_case(bool tls, const Case& c) {
  SCOPED_TRACE((tls ? "TLS: " : "plaintext: ") + c.what);
  TempDir tmp("lies");
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", kContent);
  std::optional<LyingServer> liar(std::in_place, tls, c.lie);
  const std::uint16_t port = liar->port();
  Calls calls;
  Uploader up(box, calls.config(tls, port));
  up.start();
  // Sent, then retried after each failure (or, for an uploader that
  // believes the lie, gone from the queue at once).
  const auto gone = [&] { return box.pending_count() == 0; };
  ASSERT_TRUE(wait_until([&] { return up.status().attempt >= 3 || gone(); }));
  EXPECT_GE(liar->upload_count(), 3u);
  EXPECT_EQ(liar->damaged(), 0);
  EXPECT_EQ(up.status().acked, 0u);
  EXPECT_EQ(up.status().failed, 0u);
  EXPECT_EQ(calls.count(calls.acked, "S/take.mrs"), 0u);
  EXPECT_EQ(calls.count(calls.failed, "S/take.mrs"), 0u);
  EXPECT_EQ(box.pending_count(), 1u);
  EXPECT_TRUE(box.failed().empty());
  EXPECT_NE(up.status().last_error.find(c.error), std::string::npos) << up.status().last_error;

  liar.reset();
  std::atomic<int> stored{0}, fresh{0};
  ReceiverThread honest(honest_config(tls, port, tmp.path / "in", stored, fresh));
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1; }));
  up.stop();
  EXPECT_EQ(stored.load(), 1);
  EXPECT_EQ(fresh.load(), 1);
  EXPECT_EQ(calls.count(calls.acked, "S/take.mrs"), 1u);
  EXPECT_EQ(box.pending_count(), 0u);
  EXPECT_TRUE(box.failed().empty());
  const std::string client = tls ? "wand-a" : kPlaintextClient;
  EXPECT_EQ(read_file(tmp.path / "in" / client / "S" / "take.mrs"), kContent);
  EXPECT_EQ(test::count_files(tmp.path / "in"), 1u);
}

Ack honest_ack(const Upload& u) {
  return Ack{u.session_id, u.name, u.sha256, AckStatus::Stored};
}

Lie reply(const Frame& f, Lie::End end = Lie::End::Keep) {
  return Lie{encode(f), end};
}

std::vector<Case> wrong_acks() {
  return {
      {"an ack for another session",
       [](const Upload& u, const Seen&) {
         Ack a = honest_ack(u);
         a.session_id += "x";
         return reply(a);
       },
       "instead of S/take.mrs"},
      {"an ack for another name",
       [](const Upload& u, const Seen&) {
         Ack a = honest_ack(u);
         a.name = "other.mrs";
         return reply(a);
       },
       "acked S/other.mrs"},
      {"an ack for another hash",
       [](const Upload& u, const Seen&) {
         Ack a = honest_ack(u);
         a.sha256[31] ^= 0x80;
         return reply(a);
       },
       "instead of S/take.mrs"},
      {"an ack for another hash, status already stored",
       [](const Upload& u, const Seen&) {
         Ack a = honest_ack(u);
         a.sha256 = sha256("something else");
         a.status = AckStatus::AlreadyStored;
         return reply(a);
       },
       "instead of S/take.mrs"},
  };
}

std::vector<Case> error_replies() {
  return {
      {"storage-failed for this take",
       [](const Upload& u, const Seen&) {
         return reply(
             ErrorReply{ErrorCode::StorageFailed, kNoOffset, u.session_id, u.name, "disk full"});
       },
       "server refused S/take.mrs (storage-failed: disk full)"},
      {"hash-mismatch for this take, then the server closes",
       [](const Upload& u, const Seen&) {
         return reply(ErrorReply{ErrorCode::HashMismatch, 80, u.session_id, u.name, "payload hash"},
                      Lie::End::Close);
       },
       "server refused S/take.mrs (hash-mismatch: payload hash)"},
      {"a permanent error naming another take",
       [](const Upload& u, const Seen&) {
         return reply(ErrorReply{ErrorCode::ValidationFailed, kNoOffset, u.session_id, "other.mrs",
                                 "other.mrs:1:1: unknown statement"});
       },
       "error for S/other.mrs"},
      {"a permanent error naming another session",
       [](const Upload& u, const Seen&) {
         return reply(ErrorReply{ErrorCode::Conflict, kNoOffset, "T", u.name, "stored"});
       },
       "error for T/take.mrs"},
  };
}

std::vector<Case> dropped_acks() {
  // The whole ack cut after `keep` bytes (0 = nothing sent), then the end.
  const auto cut = [](std::size_t keep, Lie::End end) {
    return [keep, end](const Upload& u, const Seen&) {
      const std::string a = ack_bytes(u);
      return Lie{a.substr(0, std::min(keep, a.size() - 1)), end};
    };
  };
  const std::string lost = "connection lost while waiting for the reply";
  return {
      {"closed before the ack", cut(0, Lie::End::Close), lost + ":"},
      {"reset before the ack", cut(0, Lie::End::Reset), lost + ":"},
      {"closed after 1 byte of the ack", cut(1, Lie::End::Close), lost + ":"},
      {"closed after the ack's header", cut(kHeaderSize, Lie::End::Close), lost + " body:"},
      {"closed one byte before the end of the ack", cut(~std::size_t{0}, Lie::End::Close),
       lost + " body:"},
      {"reset one byte before the end of the ack", cut(~std::size_t{0}, Lie::End::Reset), lost},
  };
}

TEST(UploaderLies, AnAckForAnotherSessionNameOrHashLeavesTheTakeQueued) {
  for (const bool tls : {false, true})
    for (const auto& c : wrong_acks()) run_case(tls, c);
}

TEST(UploaderLies, AnErrorReplyLeavesTheTakeQueued) {
  for (const bool tls : {false, true})
    for (const auto& c : error_replies()) run_case(tls, c);
}

TEST(UploaderLies, AConnectionDroppedBeforeOrWhileAckingLeavesTheTakeQueued) {
  for (const bool tls : {false, true})
    for (const auto& c : dropped_acks()) run_case(tls, c);
}

// A server that sends each ack twice. The first take's ack is true; its
// duplicate then arrives as the reply to the second take, which must not
// count as acked. The double serves one connection only (later ones are
// closed after the upload), so the second take is retried until an honest
// receiver stores it, once.
TEST(UploaderLies, AnAckSentTwiceDoesNotAckTheNextTake) {
  for (const bool tls : {false, true}) {
    SCOPED_TRACE(tls ? "TLS" : "plaintext");
    TempDir tmp("lies");
    Outbox box(tmp.path / "outbox");
    box.enqueue_content("S", "a.mrs", "first take\n");
    box.enqueue_content("S", "b.mrs", "second take\n");
    std::optional<LyingServer> liar(std::in_place, tls, [](const Upload& u, const Seen& seen) {
      if (seen.connection > 1) return Lie{"", Lie::End::Close};
      return Lie{ack_bytes(u) + ack_bytes(u), Lie::End::Keep};
    });
    const std::uint16_t port = liar->port();
    Calls calls;
    Uploader up(box, calls.config(tls, port));
    up.start();
    ASSERT_TRUE(wait_until([&] { return up.status().attempt >= 3 || box.pending_count() == 0; }));
    const auto seen = liar->uploads();
    ASSERT_GE(seen.size(), 4u);
    EXPECT_EQ(seen[0], "S/a.mrs");
    for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_EQ(seen[i], "S/b.mrs") << i;
    EXPECT_EQ(up.status().acked, 1u);
    EXPECT_EQ(calls.count(calls.acked, "S/a.mrs"), 1u);
    EXPECT_EQ(calls.count(calls.acked, "S/b.mrs"), 0u);
    ASSERT_EQ(box.pending().size(), 1u);
    EXPECT_EQ(box.pending()[0].name, "b.mrs");

    liar.reset();
    std::atomic<int> stored{0}, fresh{0};
    ReceiverThread honest(honest_config(tls, port, tmp.path / "in", stored, fresh));
    ASSERT_TRUE(wait_until([&] { return up.status().acked == 2; }));
    up.stop();
    EXPECT_EQ(stored.load(), 1);
    EXPECT_EQ(fresh.load(), 1);
    EXPECT_EQ(calls.count(calls.acked, "S/a.mrs"), 1u);
    EXPECT_EQ(calls.count(calls.acked, "S/b.mrs"), 1u);
    EXPECT_EQ(box.pending_count(), 0u);
    const std::string client = tls ? "wand-a" : kPlaintextClient;
    EXPECT_EQ(read_file(tmp.path / "in" / client / "S" / "b.mrs"), "second take\n");
    EXPECT_EQ(test::count_files(tmp.path / "in"), 1u);
  }
}

}  // namespace
}  // namespace wandrec::net
