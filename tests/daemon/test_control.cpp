// SPDX-License-Identifier: MIT
// Control socket: JSON request/reply round trip, permissions, stale socket
// replacement, a live socket refused, bad requests answered with errors.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <asio/io_context.hpp>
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
