// SPDX-License-Identifier: MIT
// Push through the uploader (push.hpp).
#include "studio/push.hpp"

#include <stdlib.h>

#include <condition_variable>
#include <mutex>
#include <stdexcept>

#include "daemon/net/outbox.hpp"
#include "daemon/net/uploader.hpp"

namespace wandrec::studio {
namespace fs = std::filesystem;

namespace {
// A private temporary directory, removed with everything in it.
struct TempDir {
  TempDir() {
    std::string pattern = (fs::temp_directory_path() / "wandrec-studio-push-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr)
      throw std::runtime_error("cannot create a temporary directory in " +
                               fs::temp_directory_path().string());
    path = pattern;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path path;
};
}  // namespace

PushResult push_files(const std::string& host, std::uint16_t port, const net::TlsSettings& tls,
                      const std::string& client, const std::string& session_id,
                      const std::vector<fs::path>& files, std::chrono::milliseconds timeout) {
  TempDir tmp;
  net::Outbox outbox(tmp.path / "outbox");
  for (const fs::path& f : files) outbox.enqueue(session_id, f);

  PushResult result;
  std::mutex mutex;
  std::condition_variable done;
  std::size_t finished = 0;
  net::UploaderConfig config;
  config.host = host;
  config.port = port;
  config.tls = tls;
  config.client = client;
  config.backoff.initial = std::chrono::milliseconds(100);
  config.backoff.max = std::chrono::milliseconds(1000);
  config.on_acked = [&](const net::Job& job, const net::Ack&) {
    std::lock_guard lock(mutex);
    result.acked.push_back(job.name);
    ++finished;
    done.notify_all();
  };
  config.on_failed = [&](const net::Job& job, const net::ErrorReply& e) {
    std::lock_guard lock(mutex);
    result.rejected.push_back(job.name + ": " + net::to_string(e.code) + " " + e.message);
    ++finished;
    done.notify_all();
  };
  net::Uploader uploader(outbox, config);
  uploader.start();
  {
    std::unique_lock lock(mutex);
    done.wait_for(lock, timeout, [&] { return finished == files.size(); });
  }
  uploader.stop();
  std::lock_guard lock(mutex);
  if (finished < files.size()) {
    result.error = uploader.status().last_error;
    if (result.error.empty()) result.error = "no answer from " + host + ":" + std::to_string(port);
  }
  return result;
}

}  // namespace wandrec::studio
