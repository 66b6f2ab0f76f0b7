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
constexpr std::size_t kChunk = 64 * 1024;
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
  template <class Stream>
  awaitable<void> serve_frames(Stream& s, tcp::socket& sock, const std::string& peer,
                               std::string client, bool plaintext, Clock::time_point end);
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
  const Limits limits{cfg.max_payload};
  asio::steady_timer timer(co_await asio::this_coro::executor);
  std::string chunk(kChunk, '\0');
  std::string buf;
  // Reads at most `want` bytes before `deadline`; timed_out when it passed.
  auto read =
      [&](std::size_t want,
          Clock::time_point deadline) -> awaitable<std::pair<asio::error_code, std::size_t>> {
    timer.expires_at(deadline);
    auto r =
        co_await (s.async_read_some(asio::buffer(chunk.data(), std::min(want, kChunk)), kTuple) ||
                  timer.async_wait(kTuple));
    if (r.index() == 1) co_return std::pair{asio::error_code(asio::error::timed_out), 0};
    auto [ec, n] = std::get<0>(r);
    co_return std::pair{ec, n};
  };
  bool open = true;
  bool first = true;  // the connection's first frame: a HELLO may name the client
  while (open) {
    const bool first_frame = first;
    first = false;
    buf.clear();
    std::uint64_t got = 0;  // bytes of this frame received
    std::uint64_t need = kHeaderSize;
    Clock::time_point deadline = std::min(end, Clock::now() + cfg.idle_timeout);
    Clock::time_point frame_start{};
    std::optional<FrameHeader> header;
    std::optional<UploadHead> head;
    std::optional<ErrorReply> body_error;  // the reply, once the frame is consumed
    std::unique_ptr<FileStore::Incoming> incoming;
    // Reads one frame (never beyond it); the header and the upload's fields
    // are checked as soon as they are there, the payload is streamed.
    while (got < need) {
      auto [ec, n] = co_await read(
          static_cast<std::size_t>(std::min<std::uint64_t>(need - got, kChunk)), deadline);
      if (n > 0 && got == 0) {
        frame_start = Clock::now();
        deadline = std::min(end, frame_start + cfg.io_timeout);
      }
      const std::string_view piece(chunk.data(), n);
      got += n;
      if (!head || body_error) {
        if (!body_error) buf.append(piece);
      } else if (incoming) {
        incoming->write(piece);
      }
      if (ec && got < need) {
        incoming.reset();  // nothing of a truncated frame stays, not even its temporary file
        if (ec == asio::error::timed_out) count([](Stats& st) { ++st.timed_out; });
        if (got > 0) {
          ErrorReply e{ErrorCode::Malformed, got, "", "",
                       "frame truncated: " +
                           (ec == asio::error::timed_out ? std::string("deadline passed")
                                                         : std::string("connection ended")) +
                           " after " + std::to_string(got) + " of " + std::to_string(need) +
                           " bytes"};
          rejected(e, peer);
          if (ec == asio::error::eof || ec == asio::ssl::error::stream_truncated)
            co_await send(s, encode(e), end);
        }
        co_return;
      }
      if (!header) {
        auto h = decode_header(buf, limits);
        if (h.error) {
          ErrorReply e{h.error->code, h.error->offset, "", "", h.error->message};
          rejected(e, peer);
          if (co_await send(s, encode(e), end)) co_await linger_close(sock);
          co_return;
        }
        if (!h.header) continue;
        header = h.header;
        need = kHeaderSize + header->body_length;
        if (header->type != FrameType::Upload) continue;  // small: read whole, decoded below
      }
      if (header->type == FrameType::Upload && !head && !body_error) {
        auto u = decode_upload_head(buf, limits);
        if (u.error) {
          body_error = ErrorReply{u.error->code, u.error->offset, u.error->session_id,
                                  u.error->name, u.error->message};
          // The rest of the body is read and dropped, in the time a payload
          // of that size is given.
          deadline = until(frame_start,
                           static_cast<double>(cfg.io_timeout.count()) +
                               1000.0 * static_cast<double>(header->body_length) /
                                   static_cast<double>(std::max<std::uint64_t>(cfg.min_rate, 1)),
                           end);
          continue;
        }
        if (!u.head) continue;
        head = std::move(u.head);
        deadline = until(frame_start,
                         static_cast<double>(cfg.io_timeout.count()) +
                             1000.0 * static_cast<double>(head->payload_size) /
                                 static_cast<double>(std::max<std::uint64_t>(cfg.min_rate, 1)),
                         end);
        auto b = store.begin(client, head->session_id, head->name);
        if (auto* e = std::get_if<ErrorReply>(&b)) {
          body_error = std::move(*e);
        } else {
          incoming = std::move(std::get<std::unique_ptr<FileStore::Incoming>>(b));
          incoming->write(std::string_view(buf).substr(head->size));
        }
        buf.clear();
      }
    }

    std::string reply;
    if (body_error) {
      rejected(*body_error, peer);
      reply = encode(*body_error);
    } else if (header->type == FrameType::Hello) {
      // Accepted: no reply, the client goes on with its uploads. Refused:
      // the ERROR, then the connection is closed, as nothing the client
      // sends after it may be stored under another name.
      auto d = decode_frame(buf, limits);
      std::optional<ErrorReply> e;
      if (d.error) {
        e = ErrorReply{d.error->code, d.error->offset, "", "", d.error->message};
      } else if (!plaintext) {
        e = ErrorReply{ErrorCode::UnknownType, 5, "", "",
                       "hello (type 4) at byte 5 is for plaintext links; over TLS the client "
                       "certificate's CN names the client"};
      } else if (!first_frame) {
        e = ErrorReply{ErrorCode::UnknownType, 5, "", "",
                       "hello (type 4) at byte 5 must be the connection's first frame"};
      }
      if (!e) {
        client = std::get<Hello>(*d.frame).client;
        spdlog::debug("receive: {} says it is {} (plaintext)", peer, client);
        continue;
      }
      rejected(*e, peer);
      if (co_await send(s, encode(*e), end)) co_await linger_close(sock);
      co_return;
    } else if (header->type != FrameType::Upload) {
      auto d = decode_frame(buf, limits);
      ErrorReply e =
          d.error ? ErrorReply{d.error->code, d.error->offset, d.error->session_id, d.error->name,
                               d.error->message}
                  : ErrorReply{ErrorCode::UnknownType, 5, "", "",
                               std::string("frame type ") +
                                   (header->type == FrameType::Ack ? "2 (ack)" : "3 (error)") +
                                   " at byte 5 is not a request; send upload frames "
                                   "(type 1)"};
      rejected(e, peer);
      reply = encode(e);
    } else if (const Sha256 actual = incoming->digest(); actual != head->sha256) {
      const auto d = hash_mismatch(*head, actual);
      ErrorReply e{d.code, d.offset, d.session_id, d.name, d.message};
      rejected(e, peer);
      reply = encode(e);
    } else {
      auto result = store.commit(*incoming, head->sha256);
      incoming.reset();  // the temporary file is gone before the reply
      if (auto* ack = std::get_if<Ack>(&result)) {
        StoredEvent ev{client,
                       ack->session_id,
                       ack->name,
                       store.path_of(client, ack->session_id, ack->name),
                       head->payload_size,
                       ack->sha256,
                       ack->status == AckStatus::AlreadyStored,
                       peer};
        spdlog::debug("receive: {} stored {}/{}/{} ({} bytes{})", peer, client, ev.session_id,
                      ev.name, ev.size, ev.duplicate ? ", already stored" : "");
        if (cfg.on_stored) cfg.on_stored(ev);
        if (cfg.before_ack && !cfg.before_ack(ev)) co_return;
        if (!co_await send(s, encode(*ack), end)) co_return;
        if (cfg.on_acked) cfg.on_acked(ev);
        continue;
      }
      const auto& e = std::get<ErrorReply>(result);
      rejected(e, peer);
      reply = encode(e);
    }
    incoming.reset();
    open = co_await send(s, reply, end);
  }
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
