// SPDX-License-Identifier: MIT
#include "daemon/control_server.hpp"

#include <grp.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <asio/write.hpp>
#include <cerrno>
#include <cstring>

namespace wandrec::daemon {
namespace fs = std::filesystem;
using asio::local::stream_protocol;

namespace {
constexpr std::size_t kMaxRequest = 4096;

// True when something accepts connections at `path`.
bool socket_alive(const fs::path& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  const bool alive = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return alive;
}

std::string no_group(const std::string& group) {
  return "daemon.control_group: no group named \"" + group + "\"";
}

std::string error_reply(const std::string& why) {
  return nlohmann::json{{"ok", false}, {"error", why}}.dump(
      -1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// What a JSON parse error says about the request, without the bytes it
// quotes ("last read: ..." may hold anything the client sent).
std::string parse_problem(const nlohmann::json::parse_error& e) {
  std::string what = e.what();
  const std::size_t dash = what.find(" - ");
  what = dash == std::string::npos ? "syntax error" : what.substr(dash + 3);
  const std::size_t quote = what.find("; last read");
  if (quote != std::string::npos) what.resize(quote);
  return what + " at byte " + std::to_string(e.byte);
}

using Clock = std::chrono::steady_clock;

struct Connection : std::enable_shared_from_this<Connection> {
  Connection(stream_protocol::socket s, const ControlServer::Handler& h, const ControlLimits& l,
             std::shared_ptr<ControlStats> st)
      : socket(std::move(s)),
        timer(socket.get_executor()),
        handler(h),
        limits(l),
        stats(std::move(st)),
        deadline(Clock::now() + l.deadline),
        last_byte(Clock::now()) {
    ++stats->open;
  }
  ~Connection() { --stats->open; }

  stream_protocol::socket socket;
  asio::steady_timer timer;
  const ControlServer::Handler& handler;
  ControlLimits limits;
  std::shared_ptr<ControlStats> stats;
  Clock::time_point deadline;
  Clock::time_point last_byte;
  std::string request;
  std::string reply;
  char chunk[1024];
  bool answered = false;  // the reply is written or being written
  bool draining = false;  // reading and dropping input after the reply
  bool closed = false;

  void run() {
    watch();
    read();
  }

  // One timer: fires at the earlier of idle and deadline, closes the
  // connection when either passed, else waits again.
  void watch() {
    timer.expires_at(std::min(last_byte + limits.idle, deadline));
    timer.async_wait([self = shared_from_this()](const std::error_code& ec) {
      if (ec || self->closed) return;
      const auto now = Clock::now();
      if (now >= self->deadline || now >= self->last_byte + self->limits.idle) {
        ++self->stats->timed_out;
        self->close();
        return;
      }
      self->watch();
    });
  }

  void read() {
    socket.async_read_some(asio::buffer(chunk),
                           [self = shared_from_this()](const std::error_code& ec, std::size_t n) {
                             self->on_read(ec, n);
                           });
  }

  void on_read(const std::error_code& ec, std::size_t n) {
    if (closed) return;
    if (ec) {
      // End of input: a request without its newline gets an error; after
      // an answer (or on a broken connection) it is just closed.
      if (ec == asio::error::eof && !answered && !request.empty()) {
        ++stats->bad_requests;
        respond(error_reply("request not terminated by a newline"), false);
      } else if (!answered || draining) {
        close();
      }
      return;
    }
    last_byte = Clock::now();
    if (draining) {  // the rest of an over-long request: dropped
      read();
      return;
    }
    request.append(chunk, n);
    const std::size_t nl = request.find('\n');
    if (nl != std::string::npos && nl < kMaxRequest) {
      request.resize(nl);
      respond(ControlServer::answer(handler, request, *stats), false);
    } else if (request.size() >= kMaxRequest) {
      // Answer, then read and drop the rest until the client is done (or
      // the deadline): closing with unread input would reset the
      // connection before the client reads the reply.
      ++stats->bad_requests;
      request.clear();
      respond(error_reply("request longer than 4096 bytes"), true);
    } else {
      read();
    }
  }

  void respond(std::string line, bool drain) {
    answered = true;
    draining = drain;
    reply = std::move(line) + "\n";
    asio::async_write(socket, asio::buffer(reply),
                      [self = shared_from_this(), drain](const std::error_code& ec, std::size_t) {
                        if (ec || !drain) {
                          self->close();
                          return;
                        }
                        std::error_code ignored;
                        self->socket.shutdown(stream_protocol::socket::shutdown_send, ignored);
                      });
    if (drain) read();
  }

  void close() {
    if (closed) return;
    closed = true;
    std::error_code ignored;
    timer.cancel();
    socket.close(ignored);
  }
};
}  // namespace

void check_control_socket(const fs::path& path, const std::string& group) {
  const std::string where = "daemon.control_socket " + path.string();
  if (path.native().size() >= sizeof(sockaddr_un::sun_path)) {
    throw std::runtime_error(where + ": path is " + std::to_string(path.native().size()) +
                             " bytes, a Unix socket path must be under " +
                             std::to_string(sizeof(sockaddr_un::sun_path)));
  }
  std::error_code ec;
  if (fs::is_socket(path, ec)) {
    if (socket_alive(path)) throw std::runtime_error(where + ": another daemon is listening on it");
  } else if (fs::exists(path, ec)) {
    throw std::runtime_error(where + ": exists and is not a socket");
  }
  fs::path up = path.parent_path();
  while (!up.empty() && !fs::exists(up, ec)) up = up.parent_path();
  if (up.empty()) up = ".";
  if (!fs::is_directory(up, ec)) {
    throw std::runtime_error(where + ": " + up.string() + " is not a directory");
  }
  if (::access(up.c_str(), W_OK | X_OK) != 0) {
    throw std::runtime_error(where + ": cannot create it in " + up.string() + ": " +
                             std::strerror(errno));
  }
  if (!group.empty() && !::getgrnam(group.c_str())) throw std::runtime_error(no_group(group));
}

ControlServer::ControlServer(asio::io_context& io, fs::path path, const std::string& group,
                             Handler handler, ControlLimits limits)
    : path_(std::move(path)),
      handler_(std::move(handler)),
      limits_(limits),
      acceptor_(io),
      backoff_(io) {
  check_control_socket(path_, group);
  std::error_code ec;
  if (fs::is_socket(path_, ec)) fs::remove(path_, ec);  // stale: nobody answers
  fs::create_directories(path_.parent_path(), ec);
  const stream_protocol::endpoint ep(path_.string());
  acceptor_.open(ep.protocol());
  const mode_t old = ::umask(0117);  // socket created as 0660
  acceptor_.bind(ep, ec);
  ::umask(old);
  if (ec) throw std::runtime_error(path_.string() + ": cannot bind: " + ec.message());
  acceptor_.listen();
  if (::chmod(path_.c_str(), 0660) != 0) {
    throw std::runtime_error(path_.string() + ": chmod: " + std::strerror(errno));
  }
  if (!group.empty()) {
    const struct group* g = ::getgrnam(group.c_str());
    if (!g) throw std::runtime_error(no_group(group));
    if (::chown(path_.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0) {
      throw std::runtime_error(path_.string() + ": chown to group " + group + ": " +
                               std::strerror(errno));
    }
  }
}

ControlServer::~ControlServer() {
  stop();
}

void ControlServer::start() {
  accept();
}

void ControlServer::stop() {
  if (*stopped_) return;
  *stopped_ = true;
  std::error_code ec;
  backoff_.cancel();
  acceptor_.close(ec);
  fs::remove(path_, ec);
}

std::string ControlServer::answer(const Handler& handler, const std::string& line,
                                  ControlStats& stats) {
  try {
    nlohmann::json request;
    try {
      request = nlohmann::json::parse(line);
    } catch (const nlohmann::json::parse_error& e) {
      ++stats.bad_requests;
      return error_reply("bad request: not JSON: " + parse_problem(e));
    } catch (const nlohmann::json::out_of_range&) {
      // A number too large for a double ("1e999"); its text is not echoed.
      ++stats.bad_requests;
      return error_reply("bad request: not JSON: a number is out of range");
    }
    return handler(request).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  } catch (const std::exception& e) {
    return error_reply(e.what());
  } catch (...) {
    return error_reply("internal error");
  }
}

void ControlServer::accept() {
  acceptor_.async_accept([this, stopped = stopped_](const std::error_code& ec,
                                                    stream_protocol::socket s) {
    if (*stopped) return;
    if (ec) {
      if (ec == asio::error::operation_aborted) return;
      // Out of file descriptors (or another resource): pause, do not spin.
      ++stats_->accept_errors;
      if (backoff_delay_.count() == 0) {
        spdlog::warn("control socket: accept failed: {}; pausing accepts", ec.message());
      }
      backoff_delay_ = backoff_delay_.count() == 0
                           ? std::chrono::milliseconds(50)
                           : std::min(backoff_delay_ * 2, std::chrono::milliseconds(1000));
      backoff_.expires_after(backoff_delay_);
      backoff_.async_wait([this, stopped](const std::error_code& wec) {
        if (!wec && !*stopped) accept();
      });
      return;
    }
    if (backoff_delay_.count() != 0) {
      spdlog::info("control socket: accepting again");
      backoff_delay_ = std::chrono::milliseconds(0);
    }
    ++stats_->accepted;
    if (stats_->open >= limits_.max_connections) {
      ++stats_->refused_busy;
      const std::string busy =
          error_reply("busy: " + std::to_string(stats_->open) + " control connections open") + "\n";
      std::error_code ignored;
      s.non_blocking(true, ignored);
      s.send(asio::buffer(busy), 0, ignored);
      s.close(ignored);
    } else {
      std::make_shared<Connection>(std::move(s), handler_, limits_, stats_)->run();
    }
    accept();
  });
}

}  // namespace wandrec::daemon
