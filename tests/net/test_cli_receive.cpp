// SPDX-License-Identifier: MIT
// `wandrec receive` as a process: learns its port from the "listening on"
// line, validates .mrs uploads with the reference parser, exits after
// --once N acked files or cleanly on SIGTERM, and logs stores/rejections.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "daemon/net/uploader.hpp"
#include "net_test_util.hpp"
#include "tests/support/programs.hpp"

extern char** environ;

namespace wandrec::net {
namespace {
using std::chrono::milliseconds;
using test::read_file;
using test::TempDir;
using test::wait_until;

// The example of docs/mrscript.md (a valid script).
const char* kValidMrs = R"(# crescent.mrs: wandrec motion script, language in docs/mrscript.md
mrscript 1
method crescent {
  units mm s
  origin -310.25 42 1000.125
  frame relative
  source "experiment 3: crescent drawn by hand"
  call start 0 scale 1.5 repeat once
  # keyframe information part
  keyframes 3 {
    # t px py pz vx vy vz qw qx qy qz reason
    0 0 -100 0 0 0 10.47 1 0 0 0 first
    0.5 25.9 -96.6 4.3 52.6 14.1 5.2 0.96 0 0.28 0 angle
    1 50 -86.6 5 0 0 0 0.8 0 0.6 0 last
  }
  # interpolation part
  interpolation {
    position bezier3
    orientation slerp
    outside hold
  }
}
)";

// A child process running the wandrec CLI; stdout is a pipe, stderr a file.
class Child {
 public:
  Child(std::vector<std::string> args, const std::filesystem::path& stderr_file) {
    args = wandrec::test::program_argv("tools/wandrec", std::move(args));
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
    posix_spawn_file_actions_addclose(&fa, fds[0]);
    posix_spawn_file_actions_addopen(&fa, 2, stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
    const int rc = posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    ::close(fds[1]);
    out_ = fds[0];
    if (rc != 0) throw std::runtime_error("cannot spawn " + args[0]);
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    ::close(out_);
  }
  // One line of stdout (blocking; the CTest timeout bounds a hang).
  std::string line() {
    std::string s;
    char c;
    while (::read(out_, &c, 1) == 1 && c != '\n') s.push_back(c);
    return s;
  }
  // Exit status, or -1 when it did not exit within the bound (then killed).
  int wait(milliseconds limit = milliseconds(20000)) {
    int status = 0;
    const bool done = wait_until([&] { return ::waitpid(pid_, &status, WNOHANG) == pid_; }, limit);
    if (!done) return -1;
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  void signal(int sig) { ::kill(pid_, sig); }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
};

std::uint16_t parse_port(const std::string& line) {
  const std::string prefix = "listening on 127.0.0.1:";
  if (line.rfind(prefix, 0) != 0) throw std::runtime_error("unexpected first line: " + line);
  return static_cast<std::uint16_t>(std::stoi(line.substr(prefix.size())));
}

UploaderConfig config_for(std::uint16_t port) {
  UploaderConfig c;
  c.port = port;
  c.backoff = BackoffParams{milliseconds(10), 2.0, milliseconds(100), 0.5};
  c.poll_interval = milliseconds(50);
  return c;
}

TEST(CliReceive, StoresValidatesAndExitsAfterOnceN) {
  TempDir tmp("cli");
  Child rx(
      {"receive", "--listen", "127.0.0.1:0", "--dir", (tmp.path / "in").string(), "--once", "2"},
      tmp.path / "stderr.txt");
  const std::uint16_t port = parse_port(rx.line());
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S-1", "bad.mrs", "mrscript 2\n");
  box.enqueue_content("S-1", "take.mrs", kValidMrs);
  box.enqueue_content("S-1", "take.json", "{\"keyframes\": 3}");
  std::vector<ErrorReply> rejected;
  auto cfg = config_for(port);
  cfg.on_failed = [&](const Job&, const ErrorReply& e) { rejected.push_back(e); };
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 2 && up.status().failed == 1; }));
  up.stop();
  EXPECT_EQ(rx.wait(), 0);
  EXPECT_EQ(read_file(tmp.path / "in" / "S-1" / "take.mrs"), kValidMrs);
  EXPECT_EQ(read_file(tmp.path / "in" / "S-1" / "take.json"), "{\"keyframes\": 3}");
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "in" / "S-1" / "bad.mrs"));
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].code, ErrorCode::ValidationFailed);
  EXPECT_EQ(rejected[0].message.rfind("bad.mrs:1:", 0), 0u) << rejected[0].message;
  const std::string log = read_file(tmp.path / "stderr.txt");
  EXPECT_NE(log.find("rejected S-1/bad.mrs"), std::string::npos) << log;
  EXPECT_NE(log.find("stored S-1/take.mrs"), std::string::npos) << log;
  EXPECT_NE(log.find("stored S-1/take.json"), std::string::npos) << log;
}

TEST(CliReceive, SigtermStopsItCleanly) {
  TempDir tmp("cli");
  Child rx({"receive", "--listen", "127.0.0.1:0", "--dir", (tmp.path / "in").string()},
           tmp.path / "stderr.txt");
  parse_port(rx.line());
  rx.signal(SIGTERM);
  EXPECT_EQ(rx.wait(), 0);
  EXPECT_NE(read_file(tmp.path / "stderr.txt").find("signal 15"), std::string::npos);
}

TEST(CliReceive, BadListenAddressIsAUsageError) {
  TempDir tmp("cli");
  Child rx({"receive", "--listen", "localhost-no-port", "--dir", (tmp.path / "in").string()},
           tmp.path / "stderr.txt");
  EXPECT_EQ(rx.wait(), 2);
  EXPECT_NE(read_file(tmp.path / "stderr.txt").find("is not HOST:PORT"), std::string::npos);
}

}  // namespace
}  // namespace wandrec::net
