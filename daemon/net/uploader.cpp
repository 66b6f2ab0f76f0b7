// SPDX-License-Identifier: MIT
#include "daemon/net/uploader.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <asio.hpp>
#include <asio/experimental/as_tuple.hpp>
#include <asio/experimental/awaitable_operators.hpp>
#include <cmath>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

#include "daemon/net/tls_context.hpp"

namespace wandrec::net {
namespace {

using asio::awaitable;
using asio::ip::tcp;
using TlsStream = asio::ssl::stream<tcp::socket>;
using namespace asio::experimental::awaitable_operators;
constexpr auto kTuple = asio::experimental::as_tuple(asio::use_awaitable);

// A failure of the connection or of the server: keep the job, back off.
class TransientError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string describe(const asio::error_code& ec) {
  return ec.message();
}

}  // namespace

std::chrono::milliseconds backoff_ceiling(const BackoffParams& p, unsigned attempt) {
  const double max = static_cast<double>(std::max<std::int64_t>(p.max.count(), 0));
  double c = static_cast<double>(std::max<std::int64_t>(p.initial.count(), 0)) *
             std::pow(std::max(p.factor, 1.0), static_cast<double>(attempt));
  if (!(c < max)) c = max;  // also catches inf and nan
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::floor(c)));
}

std::chrono::milliseconds backoff_delay(const BackoffParams& p, unsigned attempt, double unit) {
  const double u = std::clamp(std::isnan(unit) ? 0.0 : unit, 0.0, 1.0);
  const double j = std::clamp(std::isnan(p.jitter) ? 0.0 : p.jitter, 0.0, 1.0);
  const double c = static_cast<double>(backoff_ceiling(p, attempt).count());
  return std::chrono::milliseconds(static_cast<std::int64_t>(std::floor(c * (1.0 - j + j * u))));
}

struct Uploader::Impl {
  Impl(Outbox& o, UploaderConfig c)
      : outbox(o), cfg(std::move(c)), rng(cfg.seed ? cfg.seed : std::random_device{}()) {}

  Outbox& outbox;
  UploaderConfig cfg;
  asio::io_context io;
  tcp::socket plain{io};                  // without TLS (insecure_plaintext)
  std::optional<asio::ssl::context> ssl;  // per connection, so new files are picked up
  std::optional<TlsStream> tls;           // with TLS
  tcp::socket& lowest() { return tls ? tls->next_layer() : plain; }
  asio::steady_timer wake{io};
  asio::steady_timer backoff_timer{io};
  std::mt19937_64 rng;
  std::thread thread;
  std::mutex control;  // start/stop
  bool started = false;
  // Used on the io thread only.
  bool stopping = false;
  bool idle = false;
  unsigned attempt = 0;

  mutable std::mutex status_mutex;
  UploaderStatus st;

  template <class F>
  void update(F&& f) {
    std::lock_guard lock(status_mutex);
    f(st);
  }

  awaitable<void> run();
  awaitable<void> connect();
  awaitable<void> send_jobs(const std::vector<Job>& jobs);
  template <class Stream>
  awaitable<void> send_jobs_on(Stream& s, const std::vector<Job>& jobs);
  template <class Stream>
  awaitable<void> write_all(Stream& s, const Job& job, const std::string& frame);
  template <class Stream>
  awaitable<std::string> read_exact(Stream& s, std::size_t n, std::string_view what);
  template <class Stream>
  awaitable<Frame> read_reply(Stream& s);
  void close();
};

void Uploader::Impl::close() {
  asio::error_code ignored;
  lowest().shutdown(tcp::socket::shutdown_both, ignored);
  lowest().close(ignored);
  tls.reset();
  ssl.reset();
}

awaitable<void> Uploader::Impl::connect() {
  auto ex = co_await asio::this_coro::executor;
  const std::string where = cfg.host + ":" + std::to_string(cfg.port);
  if (auto why = check_tls_settings(cfg.tls, cfg.host)) throw TransientError(where + ": " + *why);
  if (!cfg.tls.insecure_plaintext) {
    try {
      ssl.emplace(make_client_context(cfg.tls));
    } catch (const std::exception& e) {
      throw TransientError(e.what());
    }
    tls.emplace(io, *ssl);
  }
  tcp::resolver resolver(ex);
  asio::steady_timer timer(ex);
  timer.expires_after(cfg.connect_timeout);
  auto r = co_await (resolver.async_resolve(cfg.host, std::to_string(cfg.port), kTuple) ||
                     timer.async_wait(kTuple));
  if (r.index() == 1) throw TransientError("resolving " + where + " timed out");
  auto [rec, endpoints] = std::get<0>(r);
  if (rec) throw TransientError("cannot resolve " + where + ": " + describe(rec));
  auto c = co_await (asio::async_connect(lowest(), endpoints, kTuple) || timer.async_wait(kTuple));
  if (c.index() == 1) throw TransientError("connecting to " + where + " timed out");
  auto [cec, ep] = std::get<0>(c);
  if (cec) throw TransientError("cannot connect to " + where + ": " + describe(cec));
  asio::error_code ignored;
  lowest().set_option(tcp::no_delay(true), ignored);
  if (tls) {
    expect_server_name(tls->native_handle(), cfg.host);
    timer.expires_after(cfg.io_timeout);
    auto h = co_await (tls->async_handshake(asio::ssl::stream_base::client, kTuple) ||
                       timer.async_wait(kTuple));
    if (h.index() == 1) throw TransientError("TLS handshake with " + where + " timed out");
    if (auto [hec] = std::get<0>(h); hec) {
      std::string why = describe(hec);
      const long v = SSL_get_verify_result(tls->native_handle());
      if (v != X509_V_OK) why += ": " + std::string(X509_verify_cert_error_string(v));
      throw TransientError("TLS handshake with " + where + " failed (" + why +
                           "); nothing was sent");
    }
  }
  update([](UploaderStatus& s) { s.connected = true; });
}

template <class Stream>
awaitable<void> Uploader::Impl::write_all(Stream& s, const Job& job, const std::string& frame) {
  auto ex = co_await asio::this_coro::executor;
  asio::steady_timer timer(ex);
  std::size_t sent = 0;
  const std::size_t chunk = std::max<std::size_t>(cfg.chunk_size, 1);
  while (sent < frame.size()) {
    const std::size_t n = std::min(chunk, frame.size() - sent);
    timer.expires_after(cfg.io_timeout);
    auto r = co_await (asio::async_write(s, asio::buffer(frame.data() + sent, n), kTuple) ||
                       timer.async_wait(kTuple));
    if (r.index() == 1) throw TransientError("sending " + job.name + " timed out");
    auto [ec, written] = std::get<0>(r);
    if (ec) throw TransientError("sending " + job.name + ": " + describe(ec));
    sent += written;
    if (cfg.progress) cfg.progress(job, sent, frame.size());
  }
}

template <class Stream>
awaitable<std::string> Uploader::Impl::read_exact(Stream& s, std::size_t n, std::string_view what) {
  auto ex = co_await asio::this_coro::executor;
  asio::steady_timer timer(ex);
  timer.expires_after(cfg.io_timeout);
  std::string buf(n, '\0');
  auto r = co_await (asio::async_read(s, asio::buffer(buf), kTuple) || timer.async_wait(kTuple));
  if (r.index() == 1) throw TransientError("timed out waiting for " + std::string(what));
  auto [ec, got] = std::get<0>(r);
  if (ec)
    throw TransientError("connection lost while waiting for " + std::string(what) + ": " +
                         describe(ec));
  co_return buf;
}

template <class Stream>
awaitable<Frame> Uploader::Impl::read_reply(Stream& s) {
  std::string bytes = co_await read_exact(s, kHeaderSize, "the reply");
  const Limits limits;
  auto h = decode_header(bytes, limits);
  if (h.error) throw TransientError("bad reply from the server: " + h.error->message);
  bytes +=
      co_await read_exact(s, static_cast<std::size_t>(h.header->body_length), "the reply body");
  auto d = decode_frame(bytes, limits);
  if (d.error) throw TransientError("bad reply from the server: " + d.error->message);
  co_return std::move(*d.frame);
}

awaitable<void> Uploader::Impl::send_jobs(const std::vector<Job>& jobs) {
  co_await connect();
  if (tls) {
    co_await send_jobs_on(*tls, jobs);
    co_return;
  }
  if (!cfg.client.empty()) {
    asio::steady_timer timer(co_await asio::this_coro::executor);
    timer.expires_after(cfg.io_timeout);
    const std::string hello = encode(Hello{cfg.client});
    auto r = co_await (asio::async_write(plain, asio::buffer(hello), kTuple) ||
                       timer.async_wait(kTuple));
    if (r.index() == 1) throw TransientError("sending the hello timed out");
    if (auto [ec, n] = std::get<0>(r); ec)
      throw TransientError("sending the hello: " + describe(ec));
  }
  co_await send_jobs_on(plain, jobs);
}

template <class Stream>
awaitable<void> Uploader::Impl::send_jobs_on(Stream& link, const std::vector<Job>& jobs) {
  std::size_t left = jobs.size();
  for (const auto& job : jobs) {
    if (stopping) co_return;
    std::string content;
    try {
      content = Outbox::read(job);
    } catch (const CorruptJob& e) {
      outbox.fail(job, e.what());
      --left;
      update([&](UploaderStatus& st) {
        ++st.failed;
        ++st.corrupt;
        st.pending = left;
        st.last_error = e.what();
      });
      spdlog::error("upload: {}/{} not sent: {}; moved to {}", job.session_id, job.name, e.what(),
                    (outbox.dir() / "failed").string());
      if (cfg.on_failed)
        cfg.on_failed(job, ErrorReply{ErrorCode::HashMismatch, kNoOffset, job.session_id, job.name,
                                      e.what()});
      continue;
    } catch (const std::exception&) {
      std::error_code ec;
      if (!std::filesystem::exists(job.path, ec)) {  // replaced by a newer enqueue
        --left;
        continue;
      }
      throw;
    }
    const Upload up = make_upload(job.session_id, job.name, std::move(content));
    co_await write_all(link, job, encode(up));
    const Frame reply = co_await read_reply(link);
    if (const auto* ack = std::get_if<Ack>(&reply)) {
      if (ack->session_id != job.session_id || ack->name != job.name || ack->sha256 != up.sha256)
        throw TransientError("the server acked " + ack->session_id + "/" + ack->name + " (" +
                             to_hex(ack->sha256) + ") instead of " + job.session_id + "/" +
                             job.name + " (" + to_hex(up.sha256) + ")");
      outbox.complete(job);
      attempt = 0;
      --left;
      update([&](UploaderStatus& s) {
        ++s.acked;
        s.attempt = 0;
        s.pending = left;
      });
      spdlog::debug("upload: {}/{} acked ({} bytes, sha256 {})", job.session_id, job.name,
                    up.payload.size(), to_hex(ack->sha256));
      if (cfg.on_acked) cfg.on_acked(job, *ack);
    } else if (const auto* err = std::get_if<ErrorReply>(&reply)) {
      const std::string what = to_string(err->code) + ": " + err->message;
      // An error echoing another session or name is no answer to this
      // upload (names are empty only when the server could not decode them).
      if ((!err->session_id.empty() && err->session_id != job.session_id) ||
          (!err->name.empty() && err->name != job.name))
        throw TransientError("the server sent an error for " + err->session_id + "/" + err->name +
                             " instead of " + job.session_id + "/" + job.name + " (" + what + ")");
      if (is_retryable(err->code))
        throw TransientError("server refused " + job.session_id + "/" + job.name + " (" + what +
                             ")");
      outbox.fail(job, what);
      --left;
      update([&](UploaderStatus& s) {
        ++s.failed;
        s.pending = left;
        s.last_error = job.session_id + "/" + job.name + " rejected: " + what;
      });
      spdlog::error("upload: {}/{} rejected permanently ({}), moved to {}", job.session_id,
                    job.name, what, (outbox.dir() / "failed").string());
      if (cfg.on_failed) cfg.on_failed(job, *err);
      co_return;  // the server may close after an error: start a fresh connection
    } else {
      throw TransientError("the server sent an upload or hello frame instead of a reply");
    }
  }
}

awaitable<void> Uploader::Impl::run() {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  while (!stopping) {
    std::vector<Job> jobs;
    std::string failure;
    try {
      jobs = outbox.pending();
    } catch (const std::exception& e) {
      failure = e.what();
    }
    update([&](UploaderStatus& s) { s.pending = jobs.size(); });
    if (failure.empty() && jobs.empty()) {
      wake.expires_after(cfg.poll_interval);
      idle = true;
      co_await wake.async_wait(kTuple);
      idle = false;
      continue;
    }
    if (failure.empty()) {
      try {
        co_await send_jobs(jobs);
      } catch (const std::exception& e) {
        failure = e.what();
      }
    }
    close();
    update([](UploaderStatus& s) { s.connected = false; });
    if (stopping || failure.empty()) continue;
    const auto delay = backoff_delay(cfg.backoff, attempt, unit(rng));
    ++attempt;
    update([&](UploaderStatus& s) {
      s.attempt = attempt;
      s.last_error = failure;
    });
    spdlog::warn("upload: {} (attempt {}, retrying in {} ms)", failure, attempt, delay.count());
    backoff_timer.expires_after(delay);
    co_await backoff_timer.async_wait(kTuple);
  }
}

Uploader::Uploader(Outbox& outbox, UploaderConfig config)
    : impl_(std::make_unique<Impl>(outbox, std::move(config))) {}

Uploader::~Uploader() {
  stop();
}

void Uploader::start() {
  std::lock_guard lock(impl_->control);
  if (impl_->started) throw std::logic_error("Uploader::start called twice");
  impl_->started = true;
  if (impl_->cfg.tls.insecure_plaintext)
    spdlog::warn(
        "upload: INSECURE: plaintext to {}:{}, no TLS: the server is not checked and anyone on "
        "this machine can read the uploads (insecure_plaintext, loopback only)",
        impl_->cfg.host, impl_->cfg.port);
  impl_->update([](UploaderStatus& s) { s.running = true; });
  Impl* impl = impl_.get();
  asio::co_spawn(impl->io, impl->run(), [impl](std::exception_ptr e) {
    if (!e) return;
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& ex) {
      impl->update([&](UploaderStatus& s) { s.last_error = ex.what(); });
      spdlog::error("upload: uploader stopped: {}", ex.what());
    }
  });
  impl->thread = std::thread([impl] { impl->io.run(); });
}

void Uploader::notify() {
  Impl* impl = impl_.get();
  asio::post(impl->io, [impl] {
    if (impl->idle) impl->wake.cancel();
  });
}

void Uploader::stop() {
  std::lock_guard lock(impl_->control);
  if (!impl_->thread.joinable()) return;
  Impl* impl = impl_.get();
  asio::post(impl->io, [impl] {
    impl->stopping = true;
    asio::error_code ignored;
    impl->lowest().close(ignored);
    impl->wake.cancel();
    impl->backoff_timer.cancel();
  });
  impl->thread.join();
  impl->update([](UploaderStatus& s) {
    s.running = false;
    s.connected = false;
  });
}

UploaderStatus Uploader::status() const {
  std::lock_guard lock(impl_->status_mutex);
  return impl_->st;
}

}  // namespace wandrec::net
