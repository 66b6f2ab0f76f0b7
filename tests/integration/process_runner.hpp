// SPDX-License-Identifier: MIT
#pragma once
// Child processes for the integration tests: spawn with stdout+stderr to a
// log file, wait with a deadline, kill. Every child is killed (SIGKILL) and
// reaped by its destructor, so a failing test leaves nothing running.
#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace wandrec::testing {

class Child {
 public:
  // `env`: extra NAME=VALUE entries for the child's environment.
  Child(const std::vector<std::string>& argv, const std::filesystem::path& log,
        const std::vector<std::string>& env = {});
  ~Child();
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  pid_t pid() const { return pid_; }
  // Exit code (128 + signal when killed), or nullopt on timeout.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  bool running();
  void signal(int sig);
  const std::filesystem::path& log() const { return log_; }
  std::string log_text() const;

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
  std::filesystem::path log_;
};

// Polls `pred` every 20 ms until it holds or the timeout passes.
bool wait_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout);

std::string read_file(const std::filesystem::path& p);
void write_file(const std::filesystem::path& p, const std::string& s);

}  // namespace wandrec::testing
