// SPDX-License-Identifier: MIT
#include "daemon/control_server.hpp"

#include <grp.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <asio/read_until.hpp>
#include <asio/streambuf.hpp>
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

struct Connection : std::enable_shared_from_this<Connection> {
  Connection(stream_protocol::socket s, ControlServer::Handler& h)
      : socket(std::move(s)), handler(h), buffer(kMaxRequest) {}
  stream_protocol::socket socket;
  ControlServer::Handler& handler;
  asio::streambuf buffer;
  std::string reply;

  void run() {
    auto self = shared_from_this();
    asio::async_read_until(socket, buffer, '\n', [self](const std::error_code& ec, std::size_t n) {
      nlohmann::json answer;
      if (ec) {
        answer = {{"ok", false},
                  {"error", ec == asio::error::not_found ? "request longer than 4096 bytes"
                                                         : "request not terminated by a newline"}};
      } else {
        std::string line(asio::buffers_begin(self->buffer.data()),
                         asio::buffers_begin(self->buffer.data()) + static_cast<std::ptrdiff_t>(n));
        try {
          answer = self->handler(nlohmann::json::parse(line));
        } catch (const nlohmann::json::exception& e) {
          answer = {{"ok", false}, {"error", std::string("bad request: ") + e.what()}};
        } catch (const std::exception& e) {
          answer = {{"ok", false}, {"error", e.what()}};
        }
      }
      self->reply = answer.dump() + "\n";
      asio::async_write(self->socket, asio::buffer(self->reply),
                        [self](const std::error_code&, std::size_t) {
                          std::error_code ignored;
                          self->socket.close(ignored);
                        });
    });
  }
};
}  // namespace

ControlServer::ControlServer(asio::io_context& io, fs::path path, const std::string& group,
                             Handler handler)
    : io_(io), path_(std::move(path)), handler_(std::move(handler)), acceptor_(io) {
  if (path_.native().size() >= sizeof(sockaddr_un::sun_path)) {
    throw std::runtime_error(path_.string() + ": control socket path too long");
  }
  std::error_code ec;
  if (fs::is_socket(path_, ec)) {
    if (socket_alive(path_)) {
      throw std::runtime_error(path_.string() + ": another daemon is listening on it");
    }
    fs::remove(path_, ec);
  } else if (fs::exists(path_, ec)) {
    throw std::runtime_error(path_.string() + ": exists and is not a socket");
  }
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
    if (!g) throw std::runtime_error("daemon.control_group: no group named \"" + group + "\"");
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
  if (stopped_) return;
  stopped_ = true;
  std::error_code ec;
  acceptor_.close(ec);
  fs::remove(path_, ec);
}

void ControlServer::accept() {
  acceptor_.async_accept([this](const std::error_code& ec, stream_protocol::socket s) {
    if (ec) {
      if (ec != asio::error::operation_aborted) spdlog::warn("control socket: {}", ec.message());
      if (stopped_) return;
    } else {
      std::make_shared<Connection>(std::move(s), handler_)->run();
    }
    if (!stopped_) accept();
  });
}

}  // namespace wandrec::daemon
