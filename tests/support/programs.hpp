// SPDX-License-Identifier: MIT
#pragma once
// The project's programs (tools/wandrec, daemon/wandrecd) as tests start
// them. In a cross build (cmake/toolchain-arm64.cmake) they are started
// through the same emulator CTest runs the test executables with
// (CMAKE_CROSSCOMPILING_EMULATOR, e.g. qemu-aarch64-static), natively as
// they are. WANDREC_TEST_EMULATOR (set by wandrec_add_test) is that
// emulator command, its words separated by '|', or empty.
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <string>
#include <vector>

namespace wandrec::test {

// argv of `program` (relative to the build tree) with `args`, emulator first.
inline std::vector<std::string> program_argv(const std::string& program,
                                             std::vector<std::string> args = {}) {
  std::vector<std::string> argv;
  const std::string emulator = WANDREC_TEST_EMULATOR;
  for (std::size_t b = 0; b < emulator.size();) {
    const std::size_t e = std::min(emulator.find('|', b), emulator.size());
    if (e > b) argv.push_back(emulator.substr(b, e - b));
    b = e + 1;
  }
  argv.push_back(std::string(WANDREC_BINARY_DIR) + "/" + program);
  argv.insert(argv.end(), args.begin(), args.end());
  return argv;
}

inline std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) o += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return o + "'";
}

// The same as the start of a shell command, each word quoted.
inline std::string program_command(const std::string& program) {
  std::string cmd;
  for (const std::string& w : program_argv(program))
    cmd += (cmd.empty() ? "" : " ") + shell_quote(w);
  return cmd;
}

struct CommandResult {
  int status = -1;  // exit code, or -1 if it did not exit normally
  std::string out;  // stdout (stderr is merged)
};

// Runs a shell command, stderr merged into the captured stdout.
inline CommandResult run_command(const std::string& cmd) {
  CommandResult r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = ::pclose(p);
  if (WIFEXITED(st)) r.status = WEXITSTATUS(st);
  return r;
}

}  // namespace wandrec::test
