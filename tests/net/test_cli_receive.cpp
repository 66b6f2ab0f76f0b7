// SPDX-License-Identifier: MIT
// `wandrec receive` as a process: learns its port from the "listening on"
// line, validates .mrs uploads with the reference parser, exits after
// --once N acked files or cleanly on SIGTERM, and logs stores/rejections.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <thread>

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
  // `fd_limit` > 0: runs it under `ulimit -n fd_limit` (through /bin/sh).
  Child(std::vector<std::string> args, const std::filesystem::path& stderr_file, int fd_limit = 0) {
    args = wandrec::test::program_argv("tools/wandrec", std::move(args));
    if (fd_limit > 0)
      args.insert(
          args.begin(),
          {"/bin/sh", "-c", "ulimit -n " + std::to_string(fd_limit) + " && exec \"$0\" \"$@\""});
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
  c.tls = test::test_pki().wand("wand-a");
  return c;
}

std::vector<std::string> receive_args(const std::filesystem::path& dir,
                                      std::vector<std::string> extra = {}) {
  std::vector<std::string> a{"receive",
                             "--listen",
                             "127.0.0.1:0",
                             "--dir",
                             dir.string(),
                             "--pki",
                             test::test_pki().dir.string()};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

TEST(CliReceive, StoresValidatesAndExitsAfterOnceN) {
  TempDir tmp("cli");
  Child rx(receive_args(tmp.path / "in", {"--once", "2"}), tmp.path / "stderr.txt");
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
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S-1" / "take.mrs"), kValidMrs);
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S-1" / "take.json"), "{\"keyframes\": 3}");
  EXPECT_FALSE(std::filesystem::exists(tmp.path / "in" / "wand-a" / "S-1" / "bad.mrs"));
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_EQ(rejected[0].code, ErrorCode::ValidationFailed);
  EXPECT_EQ(rejected[0].message.rfind("bad.mrs:1:", 0), 0u) << rejected[0].message;
  const std::string log = read_file(tmp.path / "stderr.txt");
  EXPECT_NE(log.find("rejected S-1/bad.mrs"), std::string::npos) << log;
  EXPECT_NE(log.find("stored wand-a/S-1/take.mrs"), std::string::npos) << log;
  EXPECT_NE(log.find("stored wand-a/S-1/take.json"), std::string::npos) << log;
}

TEST(CliReceive, SigtermStopsItCleanly) {
  TempDir tmp("cli");
  Child rx(receive_args(tmp.path / "in"), tmp.path / "stderr.txt");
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

TEST(CliReceive, WithoutTlsFilesOrPlaintextItRefusesToStart) {
  TempDir tmp("cli");
  Child rx({"receive", "--listen", "127.0.0.1:0", "--dir", (tmp.path / "in").string()},
           tmp.path / "stderr.txt");
  EXPECT_EQ(rx.wait(), 2);
  EXPECT_NE(read_file(tmp.path / "stderr.txt").find("--pki DIR"), std::string::npos);
  Child open({"receive", "--listen", "0.0.0.0:0", "--dir", (tmp.path / "in").string(),
              "--insecure-plaintext"},
             tmp.path / "stderr2.txt");
  EXPECT_EQ(open.wait(), 2);
  EXPECT_NE(read_file(tmp.path / "stderr2.txt").find("loopback"), std::string::npos);
}

TEST(CliReceive, PlaintextOnLoopbackIsLoudlyLogged) {
  TempDir tmp("cli");
  Child rx({"receive", "--listen", "127.0.0.1:0", "--dir", (tmp.path / "in").string(),
            "--insecure-plaintext", "--once", "1"},
           tmp.path / "stderr.txt");
  const std::uint16_t port = parse_port(rx.line());
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "a.txt", "x");
  auto cfg = config_for(port);
  cfg.tls = {};
  cfg.tls.insecure_plaintext = true;
  Uploader up(box, cfg);
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1; }));
  up.stop();
  EXPECT_EQ(rx.wait(), 0);
  EXPECT_EQ(read_file(tmp.path / "in" / kPlaintextClient / "S" / "a.txt"), "x");
  EXPECT_NE(read_file(tmp.path / "stderr.txt").find("INSECURE"), std::string::npos);
}

TEST(CliReceive, TheLargestMaxSizeAcceptsAnOrdinaryFile) {
  TempDir tmp("cli");
  Child rx(receive_args(tmp.path / "in", {"--max-size", "18446744073709551615", "--once", "1"}),
           tmp.path / "stderr.txt");
  const std::uint16_t port = parse_port(rx.line());
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "a.bin", test::pattern(300, 2));
  Uploader up(box, config_for(port));
  up.start();
  ASSERT_TRUE(wait_until([&] { return up.status().acked == 1 || up.status().failed == 1; }));
  up.stop();
  EXPECT_EQ(up.status().acked, 1u) << up.status().last_error;
  EXPECT_EQ(rx.wait(), 0);
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "a.bin"), test::pattern(300, 2));
}

TEST(CliReceive, OutOfFileDescriptorsItBacksOffInsteadOfSpinning) {
  TempDir tmp("cli");
  Child rx(receive_args(tmp.path / "in"), tmp.path / "stderr.txt", 24);
  const std::uint16_t port = parse_port(rx.line());
  // Far more idle connections than descriptors: accept() fails with EMFILE.
  asio::io_context io;
  std::vector<std::unique_ptr<asio::ip::tcp::socket>> idle;
  for (int i = 0; i < 60; ++i) {
    auto s = std::make_unique<asio::ip::tcp::socket>(io);
    s->connect({asio::ip::make_address("127.0.0.1"), port});
    idle.push_back(std::move(s));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  const std::string log = read_file(tmp.path / "stderr.txt");
  std::size_t failures = 0;
  for (std::size_t at = log.find("accept failed"); at != std::string::npos;
       at = log.find("accept failed", at + 1))
    ++failures;
  EXPECT_GE(failures, 1u) << log;
  EXPECT_LE(failures, 4u) << log;  // at most one line a second, not one per try
  // The descriptors come back: an honest wand is served again.
  idle.clear();
  Outbox box(tmp.path / "outbox");
  box.enqueue_content("S", "take.mrs", kValidMrs);
  Uploader up(box, config_for(port));
  up.start();
  EXPECT_TRUE(wait_until([&] { return up.status().acked == 1; })) << up.status().last_error;
  up.stop();
  EXPECT_EQ(read_file(tmp.path / "in" / "wand-a" / "S" / "take.mrs"), kValidMrs);
}

}  // namespace
}  // namespace wandrec::net
