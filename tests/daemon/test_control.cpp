// SPDX-License-Identifier: MIT
// Control socket: JSON request/reply round trip, permissions, stale socket
// replacement, a live socket refused, bad requests answered with errors;
// hostile clients (invalid UTF-8, over-long, idle and slow requests, a
// flood of connections, a process out of file descriptors).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <asio/io_context.hpp>
#include <chrono>
#include <cstring>
#include <fstream>
#include <thread>

#include "daemon/control_client.hpp"
#include "daemon/control_server.hpp"

using namespace wandrec::daemon;
namespace fs = std::filesystem;

namespace {
fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path("/tmp") / ("wandrec-ctl-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A raw client connection (no JSON on our side).
int raw_connect(const fs::path& path) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  return fd;
}

// Everything the server sends until it closes (or 5 s pass).
std::string read_to_end(int fd) {
  std::string out;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    out.append(buf, static_cast<std::size_t>(n));
  }
  return out;
}

// Sends `bytes` on a fresh connection, returns the reply.
std::string raw_request(const fs::path& path, const std::string& bytes) {
  const int fd = raw_connect(path);
  if (fd < 0) return "connect failed";
  ::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  std::string r = read_to_end(fd);
  ::close(fd);
  return r;
}

nlohmann::json ok_handler(const nlohmann::json& req) {
  return nlohmann::json{{"ok", true}, {"cmd", req.value("cmd", "")}};
}
}  // namespace

TEST(ControlSocket, RoundTripAndMode) {
  const auto dir = fresh_dir("rt");
  asio::io_context io;
  int calls = 0;
  ControlServer server(io, dir / "c.sock", "", [&](const nlohmann::json& req) {
    ++calls;
    return nlohmann::json{{"ok", true}, {"echo", req.value("cmd", "")}, {"n", calls}};
  });
  server.start();
  struct stat st {};
  ASSERT_EQ(::stat((dir / "c.sock").c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  std::thread t([&] { io.run(); });
  const auto r1 = control_request(dir / "c.sock", {{"cmd", "status"}});
  const auto r2 = control_request(dir / "c.sock", {{"cmd", "sessions"}});
  io.stop();
  t.join();
  EXPECT_EQ(r1.value("echo", ""), "status");
  EXPECT_EQ(r2.value("echo", ""), "sessions");
  EXPECT_EQ(r2.value("n", 0), 2);
  server.stop();
  EXPECT_FALSE(fs::exists(dir / "c.sock"));
}

TEST(ControlSocket, HandlerErrorsBecomeErrorReplies) {
  const auto dir = fresh_dir("bad");
  asio::io_context io;
  ControlServer server(io, dir / "c.sock", "", [](const nlohmann::json& req) -> nlohmann::json {
    throw std::runtime_error("no such thing: " + req.value("cmd", ""));
  });
  server.start();
  std::thread t([&] { io.run(); });
  const auto r = control_request(dir / "c.sock", {{"cmd", "frobnicate"}});
  io.stop();
  t.join();
  EXPECT_FALSE(r.value("ok", true));
  EXPECT_EQ(r.value("error", ""), "no such thing: frobnicate");
}

TEST(ControlSocket, StaleSocketReplacedLiveOneRefused) {
  const auto dir = fresh_dir("stale");
  {
    asio::io_context io;
    ControlServer a(io, dir / "c.sock", "", [](const nlohmann::json&) { return nlohmann::json{}; });
    // A second daemon on the same live socket is refused.
    EXPECT_THROW(ControlServer(io, dir / "c.sock", "",
                               [](const nlohmann::json&) { return nlohmann::json{}; }),
                 std::runtime_error);
  }
  // Leave a socket file behind as a crash would (bind without listen/remove).
  {
    asio::io_context io;
    asio::local::stream_protocol::acceptor acc(io);
    acc.open();
    acc.bind(asio::local::stream_protocol::endpoint((dir / "c.sock").string()));
  }
  ASSERT_TRUE(fs::is_socket(dir / "c.sock"));
  asio::io_context io;
  EXPECT_NO_THROW(ControlServer(io, dir / "c.sock", "",
                                [](const nlohmann::json&) { return nlohmann::json{}; }));
  // A regular file in its place is never removed.
  fs::remove(dir / "c.sock");
  { std::ofstream(dir / "c.sock") << "keep"; }
  EXPECT_THROW(
      ControlServer(io, dir / "c.sock", "", [](const nlohmann::json&) { return nlohmann::json{}; }),
      std::runtime_error);
  EXPECT_TRUE(fs::is_regular_file(dir / "c.sock"));
}

TEST(ControlSocket, UnknownGroupIsAnError) {
  const auto dir = fresh_dir("group");
  asio::io_context io;
  try {
    ControlServer s(io, dir / "c.sock", "no-such-group-wandrec",
                    [](const nlohmann::json&) { return nlohmann::json{}; });
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no-such-group-wandrec"), std::string::npos);
  }
}

TEST(ControlSocket, ClientNamesTheSocketWhenAbsent) {
  try {
    control_request("/tmp/wandrec-no-such.sock", {{"cmd", "status"}});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/tmp/wandrec-no-such.sock"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("is wandrecd running?"), std::string::npos);
  }
}

TEST(ControlSocket, UntrustedBytesGetErrorRepliesWithoutTheirBytes) {
  const auto dir = fresh_dir("utf8");
  asio::io_context io;
  ControlServer server(io, dir / "c.sock", "", [](const nlohmann::json& req) -> nlohmann::json {
    if (req.value("cmd", "") == "throw") throw std::runtime_error("bad \xff\xfe thing");
    return {{"ok", true}};
  });
  server.start();
  std::thread t([&] { io.run(); });
  const std::vector<std::string> hostile = {"\xff\n",
                                            "{\"cmd\":\"\xff\"}\n",
                                            "\"\xc3\n",
                                            "{\"cmd\":\"sta\xe2\x82\"}\n",
                                            std::string("\x00\x01\n", 3),
                                            "{]\n",
                                            "{\"cmd\":\"throw\"}\n"};
  for (const std::string& req : hostile) {
    const std::string reply = raw_request(dir / "c.sock", req);
    ASSERT_FALSE(reply.empty()) << "no reply to a request of " << req.size() << " bytes";
    EXPECT_EQ(reply.back(), '\n');
    const auto j = nlohmann::json::parse(reply);  // valid UTF-8 JSON
    EXPECT_FALSE(j.value("ok", true));
    EXPECT_EQ(reply.find('\xff'), std::string::npos) << reply;
    EXPECT_EQ(reply.find('\xc3'), std::string::npos) << reply;
  }
  EXPECT_NE(raw_request(dir / "c.sock", "\xff\n").find("not JSON"), std::string::npos);
  // Still serving.
  const auto r = control_request(dir / "c.sock", {{"cmd", "status"}});
  io.stop();
  t.join();
  EXPECT_TRUE(r.value("ok", false));
  EXPECT_EQ(server.stats().bad_requests, 7u);  // the throwing handler is not a bad request
}

TEST(ControlSocket, OutOfRangeNumberIsABadRequestThatDoesNotEchoIt) {
  ControlStats stats;
  bool called = false;
  const ControlServer::Handler h = [&](const nlohmann::json&) {
    called = true;
    return nlohmann::json{{"ok", true}};
  };
  for (const std::string line : {"2.5e3888", "{\"cmd\":\"status\",\"n\":-7e4321}"}) {
    const auto j = nlohmann::json::parse(ControlServer::answer(h, line, stats));
    EXPECT_FALSE(j.value("ok", true));
    const std::string error = j.value("error", "");
    EXPECT_EQ(error.rfind("bad request: not JSON", 0), 0u) << error;
    EXPECT_EQ(error.find("e3888"), std::string::npos) << error;
    EXPECT_EQ(error.find("e4321"), std::string::npos) << error;
  }
  EXPECT_FALSE(called);
  EXPECT_EQ(stats.bad_requests, 2u);
}

TEST(ControlSocket, OverlongRequestGetsTheDocumentedError) {
  const auto dir = fresh_dir("long");
  asio::io_context io;
  ControlServer server(io, dir / "c.sock", "", ok_handler);
  server.start();
  std::thread t([&] { io.run(); });
  // 5000 bytes fit the socket buffer; 1 MiB does not (the client is still
  // sending when the reply comes).
  std::vector<nlohmann::json> replies;
  for (std::size_t n : {5000u, 1u << 20}) {
    replies.push_back(control_request(dir / "c.sock", {{"cmd", std::string(n, 'x')}}));
  }
  const auto ok = control_request(dir / "c.sock", {{"cmd", std::string(4000, 'y')}});
  io.stop();
  t.join();
  for (const auto& r : replies) {
    EXPECT_FALSE(r.value("ok", true));
    EXPECT_EQ(r.value("error", ""), "request longer than 4096 bytes");
  }
  EXPECT_TRUE(ok.value("ok", false));
  EXPECT_EQ(ok.value("cmd", "").size(), 4000u);
}

TEST(ControlSocket, IdleAndSlowConnectionsAreClosedAtTheirDeadlines) {
  const auto dir = fresh_dir("idle");
  asio::io_context io;
  ControlServer server(
      io, dir / "c.sock", "", ok_handler,
      ControlLimits{std::chrono::milliseconds(200), std::chrono::milliseconds(800), 32});
  server.start();
  std::thread t([&] { io.run(); });
  // Silent client: closed after the idle limit.
  const int idle = raw_connect(dir / "c.sock");
  auto t0 = Clock::now();
  EXPECT_EQ(read_to_end(idle), "");
  const auto idle_ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0);
  ::close(idle);
  // A byte every 100 ms never trips the idle limit: closed at the deadline.
  const int slow = raw_connect(dir / "c.sock");
  t0 = Clock::now();
  for (int i = 0; i < 30; ++i) {
    if (::send(slow, "{", 1, MSG_NOSIGNAL) != 1) break;
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(read_to_end(slow), "");
  const auto slow_ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0);
  ::close(slow);
  const auto after = control_request(dir / "c.sock", {{"cmd", "status"}});
  io.stop();
  t.join();
  EXPECT_GE(idle_ms.count(), 180);
  EXPECT_LT(idle_ms.count(), 700);
  EXPECT_GE(slow_ms.count(), 700);
  EXPECT_LT(slow_ms.count(), 1500);
  EXPECT_EQ(server.stats().timed_out, 2u);
  EXPECT_TRUE(after.value("ok", false));
}

TEST(ControlSocket, ConnectionsOverTheCapAreAnsweredBusy) {
  const auto dir = fresh_dir("cap");
  asio::io_context io;
  ControlServer server(
      io, dir / "c.sock", "", ok_handler,
      ControlLimits{std::chrono::milliseconds(10000), std::chrono::milliseconds(20000), 4});
  server.start();
  std::thread t([&] { io.run(); });
  std::vector<int> held;
  for (int i = 0; i < 4; ++i) held.push_back(raw_connect(dir / "c.sock"));
  std::this_thread::sleep_for(200ms);  // all four accepted
  const auto busy = control_request(dir / "c.sock", {{"cmd", "status"}});
  for (int fd : held) ::close(fd);
  std::this_thread::sleep_for(200ms);  // their closes seen
  const auto ok = control_request(dir / "c.sock", {{"cmd", "status"}});
  io.stop();
  t.join();
  EXPECT_FALSE(busy.value("ok", true));
  EXPECT_EQ(busy.value("error", "").rfind("busy: 4 control connections open", 0), 0u)
      << busy.dump();
  EXPECT_TRUE(ok.value("ok", false));
  EXPECT_EQ(server.stats().refused_busy, 1u);
}

// A daemon out of file descriptors pauses accepting instead of spinning on
// EMFILE, and answers again once descriptors are free.
TEST(ControlSocket, OutOfFileDescriptorsBacksOffAndRecovers) {
  const auto dir = fresh_dir("nofile");
  const fs::path sock = dir / "c.sock";
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    asio::io_context io;
    ControlServer* self = nullptr;
    ControlServer server(
        io, sock, "",
        [&](const nlohmann::json& req) -> nlohmann::json {
          if (req.value("cmd", "") == "quit") io.stop();
          return {{"ok", true}, {"accept_errors", self->stats().accept_errors}};
        },
        ControlLimits{std::chrono::milliseconds(20000), std::chrono::milliseconds(30000), 1000});
    self = &server;
    server.start();
    // A low limit, filled up with /dev/null but for 4 descriptors.
    const rlimit lim{64, 64};
    if (::setrlimit(RLIMIT_NOFILE, &lim) != 0) ::_exit(3);
    std::vector<int> filler;
    for (int fd; (fd = ::open("/dev/null", O_RDONLY | O_CLOEXEC)) >= 0;) filler.push_back(fd);
    if (filler.size() < 4) ::_exit(4);
    for (int i = 0; i < 4; ++i) {
      ::close(filler.back());
      filler.pop_back();
    }
    io.run();
    ::_exit(0);
  }
  std::vector<int> flood;
  for (int i = 0; i < 200 && flood.size() < 40; ++i) {
    const int fd = raw_connect(sock);
    if (fd >= 0) {
      flood.push_back(fd);
    } else {
      std::this_thread::sleep_for(10ms);  // not listening yet
    }
  }
  ASSERT_EQ(flood.size(), 40u);
  std::this_thread::sleep_for(1500ms);  // the child is out of descriptors meanwhile
  for (int fd : flood) ::close(fd);
  nlohmann::json r;
  const auto deadline = Clock::now() + 10s;
  while (Clock::now() < deadline) {
    try {
      r = control_request(sock, {{"cmd", "status"}}, 1000ms);
      if (r.value("ok", false)) break;
    } catch (const std::exception&) {
    }
    std::this_thread::sleep_for(50ms);
  }
  try {
    control_request(sock, {{"cmd", "quit"}});
  } catch (const std::exception&) {
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(r.value("ok", false)) << r.dump();
  const auto errors = r.value("accept_errors", 0u);
  EXPECT_GE(errors, 1u) << "the child never ran out of descriptors";
  // 1.5 s of backoff from 50 ms doubling to 1 s: a handful of attempts.
  EXPECT_LE(errors, 10u);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
}
