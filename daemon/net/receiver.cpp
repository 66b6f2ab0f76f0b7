// SPDX-License-Identifier: MIT
#include "daemon/net/receiver.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <asio.hpp>
#include <asio/experimental/as_tuple.hpp>
#include <asio/experimental/awaitable_operators.hpp>
#include <mutex>
#include <optional>
#include <set>

#include "daemon/net/tls_context.hpp"

namespace wandrec::net {
namespace {

using asio::awaitable;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;
using TlsStream = asio::ssl::stream<tcp::socket>;
using namespace asio::experimental::awaitable_operators;
constexpr auto kTuple = asio::experimental::as_tuple(asio::use_awaitable);
constexpr std::size_t kChunk = std::size_t{64} * 1024;
constexpr auto kDrainTime = std::chrono::milliseconds(2000);
constexpr auto kAcceptBackoffMin = std::chrono::milliseconds(50);
constexpr auto kAcceptBackoffMax = std::chrono::milliseconds(1000);

std::string peer_of(const tcp::socket& s) {
  asio::error_code ec;
  const auto ep = s.remote_endpoint(ec);
  if (ec) return "?";
  return ep.address().to_string() + ":" + std::to_string(ep.port());
}

// At most one line a second per kind of trouble; the lines left out are
// counted in the next one.
class LogLimit {
 public:
  template <class... Args>
  void warn(spdlog::format_string_t<Args...> fmt, Args&&... args) {
    const auto now = Clock::now();
    if (now < next_) {
      ++suppressed_;
      return;
    }
    next_ = now + std::chrono::seconds(1);
    const std::string line = fmt::format(fmt, std::forward<Args>(args)...);
    if (suppressed_ > 0)
      spdlog::warn("{} ({} more like it in the last second)", line, suppressed_);
    else
      spdlog::warn("{}", line);
    suppressed_ = 0;
  }

 private:
  Clock::time_point next_{};
  std::uint64_t suppressed_ = 0;
};

// One accepted connection: a plain socket or a TLS stream over one.
struct Conn {
  explicit Conn(tcp::socket s) : plain(std::move(s)) {}
  Conn(tcp::socket s, asio::ssl::context& ctx) : tls(std::in_place, std::move(s), ctx) {}
  tcp::socket& lowest() { return tls ? tls->next_layer() : *plain; }
  void close() {
    asio::error_code ignored;
    lowest().close(ignored);
  }
  std::optional<tcp::socket> plain;
  std::optional<TlsStream> tls;
};

// A point in time `ms` after `from`, capped at `cap`.
Clock::time_point until(Clock::time_point from, double ms, Clock::time_point cap) {
  const double room =
      std::chrono::duration<double, std::milli>(cap - from).count();  // >= 0 not assumed
  if (!(ms < room)) return cap;
  return from +
         std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(ms));
}

// One connection's side of the exchange: the stream frames arrive on, the
// peer and client (a plaintext client may name itself in a first HELLO),
// the connection's end, and reads each bounded by a deadline.
template <class Stream>
struct Link {
  Link(Stream& s_, tcp::socket& sock_, const std::string& peer_, std::string client_,
       bool plaintext_, Clock::time_point end_, const asio::any_io_executor& ex)
      : s(s_),
        sock(sock_),
        peer(peer_),
        client(std::move(client_)),
        plaintext(plaintext_),
        end(end_),
        timer(ex) {}

  // At most `want` bytes before `deadline`, as a view of `chunk`;
  // asio::error::timed_out when the deadline passed.
  awaitable<std::pair<asio::error_code, std::string_view>> read(std::size_t want,
                                                                Clock::time_point deadline) {
    timer.expires_at(deadline);
    auto r =
        co_await (s.async_read_some(asio::buffer(chunk.data(), std::min(want, kChunk)), kTuple) ||
                  timer.async_wait(kTuple));
    if (r.index() == 1)
      co_return std::pair{asio::error_code(asio::error::timed_out), std::string_view()};
    auto [ec, n] = std::get<0>(r);
    co_return std::pair{ec, std::string_view(chunk.data(), n)};
  }

  Stream& s;
  tcp::socket& sock;
  const std::string& peer;
  std::string client;
  bool plaintext;
  bool first_frame = true;  // until the first frame is answered
  Clock::time_point end;
  asio::steady_timer timer;
  std::string chunk = std::string(kChunk, '\0');
};

// What is known of the frame being read.
struct FrameInProgress {
  std::string buf;        // the header and an upload's fields (its payload is streamed)
  std::uint64_t got = 0;  // bytes of this frame received
  std::uint64_t need = kHeaderSize;
  Clock::time_point deadline;
  Clock::time_point start{};  // when its first byte came
  std::optional<FrameHeader> header;
  std::optional<UploadHead> head;
  std::optional<ErrorReply> body_error;  // the reply, once the frame is consumed
  std::unique_ptr<FileStore::Incoming> incoming;

  bool is_upload() const { return header && header->type == FrameType::Upload; }
  // Keeps `piece`: in buf until the upload's fields are read, then in the
  // incoming file; after an error, nowhere.
  void take(std::string_view piece) {
    if (!head || body_error) {
      if (!body_error) buf.append(piece);
    } else if (incoming) {
      incoming->write(piece);
    }
  }
};

}  // namespace

struct Receiver::State : std::enable_shared_from_this<State> {
  State(asio::io_context& io_, ReceiverConfig c)
      : io(io_), cfg(std::move(c)), store(cfg.dir, cfg.validator), acceptor(io_) {
    if (auto why = check_tls_settings(cfg.tls, cfg.host))
      throw std::runtime_error("receive: " + *why);
    if (!cfg.tls.insecure_plaintext) tls.emplace(make_server_context(cfg.tls));
    const tcp::endpoint ep(asio::ip::make_address(cfg.host), cfg.port);
    acceptor.open(ep.protocol());
    acceptor.set_option(tcp::acceptor::reuse_address(true));
    acceptor.bind(ep);
    acceptor.listen();
    bound = acceptor.local_endpoint();
  }

  asio::io_context& io;
  ReceiverConfig cfg;
  FileStore store;
  std::optional<asio::ssl::context> tls;
  tcp::acceptor acceptor;
  tcp::endpoint bound;
  LogLimit accept_log, limit_log, tls_log;
  mutable std::mutex mutex;  // guards connections, stopped and stats
  std::set<std::shared_ptr<Conn>> connections;
  bool stopped = false;
  Stats stats;

  template <class F>
  void count(F&& f) {
    std::lock_guard lock(mutex);
    f(stats);
  }

  awaitable<void> accept_loop();
  awaitable<void> serve(std::shared_ptr<Conn> conn);
  // Reads frames and answers each until the connection is done with.
  template <class Stream>
  awaitable<void> serve_frames(Stream& s, tcp::socket& sock, const std::string& peer,
                               std::string client, bool plaintext, Clock::time_point end);
  // Reads one frame (never beyond it): the header and an upload's fields are
  // checked as soon as they are there, the payload is streamed into the
  // store. False when the connection is done with (truncated, bad header).
  template <class Stream>
  awaitable<bool> read_frame(Link<Stream>& l, FrameInProgress& f);
  // A frame that ended early: dropped, and a peer that closed hears why.
  template <class Stream>
  awaitable<void> truncated(Link<Stream>& l, FrameInProgress& f, asio::error_code ec);
  // When a body of `bytes` that began at `start` must be in (at most `end`).
  Clock::time_point payload_deadline(Clock::time_point start, std::uint64_t bytes,
                                     Clock::time_point end) const;
  // An upload's fields, once all there: checked, then the payload's file
  // begun in the store, or the error the rest of the body is read for.
  void begin_upload(FrameInProgress& f, const std::string& client, Clock::time_point end,
                    const Limits& limits);
  // Why a frame read whole is refused; nothing for an intact upload.
  std::optional<ErrorReply> refusal(const FrameInProgress& f) const;
  // A HELLO: the plaintext client's name taken (no reply), or refused with
  // an ERROR and the connection closed. False when the connection is done
  // with.
  template <class Stream>
  awaitable<bool> hello(Link<Stream>& l, const FrameInProgress& f);
  // Stores and acks an intact upload, or replies with the refusal. False
  // when the connection is done with.
  template <class Stream>
  awaitable<bool> answer(Link<Stream>& l, FrameInProgress& f);
  // A stored upload: told to the callbacks and acked. False when the
  // connection is done with.
  template <class Stream>
  awaitable<bool> acknowledge(Link<Stream>& l, const Ack& ack, std::uint64_t size);
  template <class Stream>
  awaitable<bool> send(Stream& s, const std::string& bytes, Clock::time_point end);
  awaitable<void> linger_close(tcp::socket& sock);
  void rejected(const ErrorReply& r, const std::string& peer);
};

void Receiver::State::rejected(const ErrorReply& r, const std::string& peer) {
  spdlog::debug("receive: {} rejected {}/{}: {} {}", peer, r.session_id, r.name, to_string(r.code),
                r.message);
  if (cfg.on_rejected) cfg.on_rejected(RejectedEvent{r, peer});
}

template <class Stream>
awaitable<bool> Receiver::State::send(Stream& s, const std::string& bytes, Clock::time_point end) {
  asio::steady_timer timer(co_await asio::this_coro::executor);
  timer.expires_at(std::min(end, Clock::now() + cfg.io_timeout));
  auto r = co_await (asio::async_write(s, asio::buffer(bytes), kTuple) || timer.async_wait(kTuple));
  if (r.index() == 1) co_return false;
  co_return !std::get<0>(std::get<0>(r));
}

// After a header error: stop sending, read and discard for a short while so
// the reply is not destroyed by a TCP reset, then close.
awaitable<void> Receiver::State::linger_close(tcp::socket& sock) {
  asio::error_code ec;
  sock.shutdown(tcp::socket::shutdown_send, ec);
  asio::steady_timer timer(co_await asio::this_coro::executor);
  timer.expires_after(kDrainTime);
  std::string sink(kChunk, '\0');
  for (;;) {
    auto r =
        co_await (sock.async_read_some(asio::buffer(sink), kTuple) || timer.async_wait(kTuple));
    if (r.index() == 1 || std::get<0>(std::get<0>(r))) break;  // time is up, EOF or error
  }
  sock.close(ec);
}

template <class Stream>
awaitable<void> Receiver::State::serve_frames(Stream& s, tcp::socket& sock, const std::string& peer,
                                              std::string client, bool plaintext,
                                              Clock::time_point end) {
  Link<Stream> link(s, sock, peer, std::move(client), plaintext, end,
                    co_await asio::this_coro::executor);
  for (;; link.first_frame = false) {
    FrameInProgress f;
    f.deadline = std::min(end, Clock::now() + cfg.idle_timeout);
    if (!co_await read_frame(link, f)) co_return;
    // Two statements, not `co_await (c ? hello(..) : answer(..))`: GCC 12
    // miscompiles a co_await on a conditional of two awaitables (a crash).
    bool open = false;
    if (!f.body_error && f.header->type == FrameType::Hello) {
      open = co_await hello(link, f);
    } else {
      open = co_await answer(link, f);
    }
    if (!open) co_return;
  }
}

template <class Stream>
awaitable<bool> Receiver::State::read_frame(Link<Stream>& l, FrameInProgress& f) {
  const Limits limits{cfg.max_payload};
  while (f.got < f.need) {
    auto [ec, piece] = co_await l.read(
        static_cast<std::size_t>(std::min<std::uint64_t>(f.need - f.got, kChunk)), f.deadline);
    if (!piece.empty() && f.got == 0) {
      f.start = Clock::now();
      f.deadline = std::min(l.end, f.start + cfg.io_timeout);
    }
    f.got += piece.size();
    f.take(piece);
    if (ec && f.got < f.need) {
      co_await truncated(l, f, ec);
      co_return false;
    }
    if (!f.header) {
      auto h = decode_header(f.buf, limits);
      if (h.error) {
        ErrorReply e{h.error->code, h.error->offset, "", "", h.error->message};
        rejected(e, l.peer);
        if (co_await send(l.s, encode(e), l.end)) co_await linger_close(l.sock);
        co_return false;
      }
      if (!h.header) continue;
      f.header = h.header;
      f.need = kHeaderSize + f.header->body_length;
      if (!f.is_upload()) continue;  // small: read whole, decoded by refusal()
    }
    if (f.is_upload() && !f.head && !f.body_error) begin_upload(f, l.client, l.end, limits);
  }
  co_return true;
}

template <class Stream>
awaitable<void> Receiver::State::truncated(Link<Stream>& l, FrameInProgress& f,
                                           asio::error_code ec) {
  f.incoming.reset();  // nothing of a truncated frame stays, not even its temporary file
  const bool timed_out = ec == asio::error::timed_out;
  if (timed_out) count([](Stats& st) { ++st.timed_out; });
  if (f.got == 0) co_return;
  ErrorReply e{
      ErrorCode::Malformed, f.got, "", "",
      "frame truncated: " + std::string(timed_out ? "deadline passed" : "connection ended") +
          " after " + std::to_string(f.got) + " of " + std::to_string(f.need) + " bytes"};
  rejected(e, l.peer);
  if (ec == asio::error::eof || ec == asio::ssl::error::stream_truncated)
    co_await send(l.s, encode(e), l.end);
}

Clock::time_point Receiver::State::payload_deadline(Clock::time_point start, std::uint64_t bytes,
                                                    Clock::time_point end) const {
  return until(start,
               static_cast<double>(cfg.io_timeout.count()) +
                   1000.0 * static_cast<double>(bytes) /
                       static_cast<double>(std::max<std::uint64_t>(cfg.min_rate, 1)),
               end);
}

void Receiver::State::begin_upload(FrameInProgress& f, const std::string& client,
                                   Clock::time_point end, const Limits& limits) {
  auto u = decode_upload_head(f.buf, limits);
  if (u.error) {
    f.body_error = ErrorReply{u.error->code, u.error->offset, u.error->session_id, u.error->name,
                              u.error->message};
    // The rest of the body is read and dropped, in the time a payload of
    // that size is given.
    f.deadline = payload_deadline(f.start, f.header->body_length, end);
    return;
  }
  if (!u.head) return;
  f.head = std::move(u.head);
  f.deadline = payload_deadline(f.start, f.head->payload_size, end);
  auto b = store.begin(client, f.head->session_id, f.head->name);
  if (auto* e = std::get_if<ErrorReply>(&b)) {
    f.body_error = std::move(*e);
  } else {
    f.incoming = std::move(std::get<std::unique_ptr<FileStore::Incoming>>(b));
    f.incoming->write(std::string_view(f.buf).substr(f.head->size));
  }
  f.buf.clear();
}

std::optional<ErrorReply> Receiver::State::refusal(const FrameInProgress& f) const {
  if (f.body_error) return f.body_error;
  if (!f.is_upload()) {
    auto d = decode_frame(f.buf, Limits{cfg.max_payload});
    if (d.error) {
      return ErrorReply{d.error->code, d.error->offset, d.error->session_id, d.error->name,
                        d.error->message};
    }
    return ErrorReply{ErrorCode::UnknownType, 5, "", "",
                      std::string("frame type ") +
                          (f.header->type == FrameType::Ack ? "2 (ack)" : "3 (error)") +
                          " at byte 5 is not a request; send upload frames (type 1)"};
  }
  if (const Sha256 actual = f.incoming->digest(); actual != f.head->sha256) {
    const auto d = hash_mismatch(*f.head, actual);
    return ErrorReply{d.code, d.offset, d.session_id, d.name, d.message};
  }
  return std::nullopt;
}

template <class Stream>
awaitable<bool> Receiver::State::hello(Link<Stream>& l, const FrameInProgress& f) {
  // Refused: the ERROR, then the connection is closed, as nothing the
  // client sends after it may be stored under another name.
  auto d = decode_frame(f.buf, Limits{cfg.max_payload});
  std::optional<ErrorReply> e;
  if (d.error) {
    e = ErrorReply{d.error->code, d.error->offset, "", "", d.error->message};
  } else if (!l.plaintext) {
    e = ErrorReply{ErrorCode::UnknownType, 5, "", "",
                   "hello (type 4) at byte 5 is for plaintext links; over TLS the client "
                   "certificate's CN names the client"};
  } else if (!l.first_frame) {
    e = ErrorReply{ErrorCode::UnknownType, 5, "", "",
                   "hello (type 4) at byte 5 must be the connection's first frame"};
  }
  if (!e) {
    l.client = std::get<Hello>(*d.frame).client;
    spdlog::debug("receive: {} says it is {} (plaintext)", l.peer, l.client);
    co_return true;
  }
  rejected(*e, l.peer);
  if (co_await send(l.s, encode(*e), l.end)) co_await linger_close(l.sock);
  co_return false;
}

template <class Stream>
awaitable<bool> Receiver::State::answer(Link<Stream>& l, FrameInProgress& f) {
  std::optional<ErrorReply> e = refusal(f);
  if (!e) {
    auto result = store.commit(*f.incoming, f.head->sha256);
    f.incoming.reset();  // the temporary file is gone before the reply
    if (const auto* ack = std::get_if<Ack>(&result)) {
      co_return co_await acknowledge(l, *ack, f.head->payload_size);
    }
    e = std::get<ErrorReply>(result);
  }
  rejected(*e, l.peer);
  f.incoming.reset();
  co_return co_await send(l.s, encode(*e), l.end);
}

template <class Stream>
awaitable<bool> Receiver::State::acknowledge(Link<Stream>& l, const Ack& ack, std::uint64_t size) {
  StoredEvent ev{l.client,
                 ack.session_id,
                 ack.name,
                 store.path_of(l.client, ack.session_id, ack.name),
                 size,
                 ack.sha256,
                 ack.status == AckStatus::AlreadyStored,
                 l.peer};
  spdlog::debug("receive: {} stored {}/{}/{} ({} bytes{})", l.peer, l.client, ev.session_id,
                ev.name, ev.size, ev.duplicate ? ", already stored" : "");
  if (cfg.on_stored) cfg.on_stored(ev);
  if (cfg.before_ack && !cfg.before_ack(ev)) co_return false;
  if (!co_await send(l.s, encode(ack), l.end)) co_return false;
  if (cfg.on_acked) cfg.on_acked(ev);
  co_return true;
}

awaitable<void> Receiver::State::serve(std::shared_ptr<Conn> conn) {
  auto self = shared_from_this();
  const std::string peer = peer_of(conn->lowest());
  const Clock::time_point end = Clock::now() + cfg.connection_timeout;
  if (!conn->tls) {
    co_await serve_frames(conn->lowest(), conn->lowest(), peer, kPlaintextClient, true, end);
    conn->close();
    co_return;
  }
  asio::steady_timer timer(co_await asio::this_coro::executor);
  timer.expires_at(std::min(end, Clock::now() + cfg.io_timeout));
  auto r = co_await (conn->tls->async_handshake(asio::ssl::stream_base::server, kTuple) ||
                     timer.async_wait(kTuple));
  std::string why;
  if (r.index() == 1) {
    why = "no TLS handshake within the timeout";
  } else if (auto [ec] = std::get<0>(r); ec) {
    why = ec.message();
  }
  std::string client;
  if (why.empty()) {
    client = peer_common_name(conn->tls->native_handle());
    if (auto bad = check_name(client, kMaxSessionIdLength))
      why = "the client certificate's CN " + *bad;
  }
  if (!why.empty()) {
    count([](Stats& st) { ++st.refused_tls; });
    tls_log.warn("receive: refused {}: {}", peer, why);
    conn->close();
    co_return;
  }
  spdlog::debug("receive: {} is {}", peer, client);
  co_await serve_frames(*conn->tls, conn->lowest(), peer, client, false, end);
  conn->close();
}

awaitable<void> Receiver::State::accept_loop() {
  auto self = shared_from_this();
  auto backoff = kAcceptBackoffMin;
  asio::steady_timer pause(acceptor.get_executor());
  for (;;) {
    auto [ec, socket] = co_await acceptor.async_accept(kTuple);
    if (ec) {
      if (ec == asio::error::operation_aborted || !acceptor.is_open()) co_return;
      count([](Stats& st) { ++st.accept_errors; });
      accept_log.warn("receive: accept failed: {}; next try in {} ms", ec.message(),
                      backoff.count());
      pause.expires_after(backoff);
      co_await pause.async_wait(kTuple);
      backoff = std::min(backoff * 2, kAcceptBackoffMax);
      continue;
    }
    backoff = kAcceptBackoffMin;
    std::shared_ptr<Conn> conn;
    {
      std::lock_guard lock(mutex);
      if (stopped) co_return;
      if (connections.size() >= cfg.max_connections) {
        ++stats.over_limit;
      } else {
        ++stats.accepted;
        conn = tls ? std::make_shared<Conn>(std::move(socket), *tls)
                   : std::make_shared<Conn>(std::move(socket));
        connections.insert(conn);
      }
    }
    if (!conn) {
      limit_log.warn("receive: {} connections open (the maximum), closing the one from {}",
                     cfg.max_connections, peer_of(socket));
      asio::error_code ignored;
      socket.close(ignored);
      continue;
    }
    asio::co_spawn(acceptor.get_executor(), serve(conn), [self, conn](std::exception_ptr e) {
      conn->close();
      {
        std::lock_guard lock(self->mutex);
        self->connections.erase(conn);
      }
      if (!e) return;
      try {
        std::rethrow_exception(e);
      } catch (const std::exception& ex) {
        spdlog::error("receive: connection failed: {}", ex.what());
      }
    });
  }
}

Receiver::Receiver(asio::io_context& io, ReceiverConfig config)
    : state_(std::make_shared<State>(io, std::move(config))) {}

Receiver::~Receiver() {
  stop();
}

void Receiver::start() {
  auto st = state_;
  asio::co_spawn(st->io, st->accept_loop(), [](std::exception_ptr e) {
    if (!e) return;
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& ex) {
      spdlog::error("receive: accept loop failed: {}", ex.what());
    }
  });
}

void Receiver::stop() {
  auto st = state_;
  asio::post(st->io, [st] {
    std::set<std::shared_ptr<Conn>> conns;
    {
      std::lock_guard lock(st->mutex);
      if (st->stopped) return;
      st->stopped = true;
      conns = st->connections;
    }
    asio::error_code ignored;
    st->acceptor.close(ignored);
    for (const auto& c : conns) c->close();
  });
}

std::uint16_t Receiver::port() const {
  return state_->bound.port();
}

std::string Receiver::address() const {
  return state_->bound.address().to_string();
}

Receiver::Stats Receiver::stats() const {
  std::lock_guard lock(state_->mutex);
  return state_->stats;
}

}  // namespace wandrec::net
