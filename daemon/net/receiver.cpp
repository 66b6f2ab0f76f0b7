// SPDX-License-Identifier: MIT
#include "daemon/net/receiver.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <asio.hpp>
#include <asio/experimental/as_tuple.hpp>
#include <asio/experimental/awaitable_operators.hpp>
#include <mutex>
#include <set>

namespace wandrec::net {
namespace {

using asio::awaitable;
using asio::ip::tcp;
using namespace asio::experimental::awaitable_operators;
constexpr auto kTuple = asio::experimental::as_tuple(asio::use_awaitable);
constexpr std::size_t kChunk = 64 * 1024;
constexpr auto kDrainTime = std::chrono::milliseconds(2000);

std::string peer_of(const tcp::socket& s) {
  asio::error_code ec;
  const auto ep = s.remote_endpoint(ec);
  if (ec) return "?";
  return ep.address().to_string() + ":" + std::to_string(ep.port());
}

}  // namespace

struct Receiver::State : std::enable_shared_from_this<State> {
  State(asio::io_context& io_, ReceiverConfig c)
      : io(io_), cfg(std::move(c)), store(cfg.dir, cfg.validator), acceptor(io_) {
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
  tcp::acceptor acceptor;
  tcp::endpoint bound;
  std::mutex mutex;  // guards connections and stopped
  std::set<std::shared_ptr<tcp::socket>> connections;
  bool stopped = false;

  awaitable<void> accept_loop();
  awaitable<void> serve(std::shared_ptr<tcp::socket> sock);
  awaitable<bool> send(tcp::socket& sock, const std::string& bytes);
  awaitable<void> linger_close(tcp::socket& sock);
  void rejected(const ErrorReply& r, const std::string& peer);
};

void Receiver::State::rejected(const ErrorReply& r, const std::string& peer) {
  spdlog::debug("receive: {} rejected {}/{}: {} {}", peer, r.session_id, r.name, to_string(r.code),
                r.message);
  if (cfg.on_rejected) cfg.on_rejected(RejectedEvent{r, peer});
}

awaitable<bool> Receiver::State::send(tcp::socket& sock, const std::string& bytes) {
  asio::steady_timer timer(co_await asio::this_coro::executor);
  timer.expires_after(cfg.io_timeout);
  auto r =
      co_await (asio::async_write(sock, asio::buffer(bytes), kTuple) || timer.async_wait(kTuple));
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

awaitable<void> Receiver::State::serve(std::shared_ptr<tcp::socket> sock) {
  auto self = shared_from_this();
  const std::string peer = peer_of(*sock);
  const Limits limits{cfg.max_payload};
  asio::steady_timer timer(co_await asio::this_coro::executor);
  std::string buf;
  std::string chunk(kChunk, '\0');
  bool open = true;
  while (open) {
    buf.clear();
    std::size_t need = kHeaderSize;
    bool header_done = false;
    // Read exactly one frame (never beyond it), checking the header early.
    while (buf.size() < need) {
      timer.expires_after(buf.empty() ? cfg.idle_timeout : cfg.io_timeout);
      const std::size_t want = std::min(kChunk, need - buf.size());
      auto r = co_await (sock->async_read_some(asio::buffer(chunk.data(), want), kTuple) ||
                         timer.async_wait(kTuple));
      std::size_t n = 0;
      asio::error_code ec;
      if (r.index() == 1) {
        ec = asio::error::timed_out;
      } else {
        std::tie(ec, n) = std::get<0>(r);
      }
      buf.append(chunk.data(), n);
      if (ec && buf.size() < need) {
        if (!buf.empty()) {
          ErrorReply e{ErrorCode::Malformed, buf.size(), "", "",
                       "frame truncated: " +
                           (ec == asio::error::timed_out ? std::string("no data for a while")
                                                         : std::string("connection ended")) +
                           " after " + std::to_string(buf.size()) + " of " + std::to_string(need) +
                           " bytes"};
          rejected(e, peer);
          if (ec == asio::error::eof) co_await send(*sock, encode(e));
        }
        asio::error_code ignored;
        sock->close(ignored);
        co_return;
      }
      if (!header_done) {
        auto h = decode_header(buf, limits);
        if (h.error) {
          ErrorReply e{h.error->code, h.error->offset, "", "", h.error->message};
          rejected(e, peer);
          if (co_await send(*sock, encode(e))) co_await linger_close(*sock);
          asio::error_code ignored;
          sock->close(ignored);
          co_return;
        }
        if (h.header) {
          header_done = true;
          need = kHeaderSize + static_cast<std::size_t>(h.header->body_length);
        }
      }
    }

    auto d = decode_frame(buf, limits);
    std::string reply;
    if (d.error) {
      ErrorReply e{d.error->code, d.error->offset, d.error->session_id, d.error->name,
                   d.error->message};
      rejected(e, peer);
      reply = encode(e);
    } else if (auto* up = std::get_if<Upload>(&*d.frame)) {
      auto result = store.put(*up);
      if (auto* ack = std::get_if<Ack>(&result)) {
        StoredEvent ev{ack->session_id,
                       ack->name,
                       store.path_of(ack->session_id, ack->name),
                       up->payload.size(),
                       ack->sha256,
                       ack->status == AckStatus::AlreadyStored,
                       peer};
        spdlog::debug("receive: {} stored {}/{} ({} bytes{})", peer, ev.session_id, ev.name,
                      ev.size, ev.duplicate ? ", already stored" : "");
        if (cfg.on_stored) cfg.on_stored(ev);
        if (cfg.before_ack && !cfg.before_ack(ev)) {
          asio::error_code ignored;
          sock->close(ignored);
          co_return;
        }
        if (co_await send(*sock, encode(*ack))) {
          if (cfg.on_acked) cfg.on_acked(ev);
          continue;
        }
        break;
      } else {
        const auto& e = std::get<ErrorReply>(result);
        rejected(e, peer);
        reply = encode(e);
      }
    } else {
      ErrorReply e{ErrorCode::UnknownType, 5, "", "",
                   std::string("frame type ") +
                       (std::holds_alternative<Ack>(*d.frame) ? "2 (ack)" : "3 (error)") +
                       " at byte 5 is not a request; send upload frames (type 1)"};
      rejected(e, peer);
      reply = encode(e);
    }
    open = co_await send(*sock, reply);
  }
  asio::error_code ignored;
  sock->close(ignored);
}

awaitable<void> Receiver::State::accept_loop() {
  auto self = shared_from_this();
  for (;;) {
    auto [ec, socket] = co_await acceptor.async_accept(kTuple);
    if (ec) {
      if (ec == asio::error::operation_aborted || !acceptor.is_open()) co_return;
      spdlog::warn("receive: accept failed: {}", ec.message());
      continue;
    }
    auto sock = std::make_shared<tcp::socket>(std::move(socket));
    {
      std::lock_guard lock(mutex);
      if (stopped) co_return;
      connections.insert(sock);
    }
    asio::co_spawn(acceptor.get_executor(), serve(sock), [self, sock](std::exception_ptr e) {
      {
        std::lock_guard lock(self->mutex);
        self->connections.erase(sock);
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
    std::set<std::shared_ptr<tcp::socket>> conns;
    {
      std::lock_guard lock(st->mutex);
      if (st->stopped) return;
      st->stopped = true;
      conns = st->connections;
    }
    asio::error_code ignored;
    st->acceptor.close(ignored);
    for (const auto& s : conns) s->close(ignored);
  });
}

std::uint16_t Receiver::port() const {
  return state_->bound.port();
}

std::string Receiver::address() const {
  return state_->bound.address().to_string();
}

}  // namespace wandrec::net
