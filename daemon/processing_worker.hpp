// SPDX-License-Identifier: MIT
#pragma once
// ProcessingWorker: one thread that processes finished takes in order
// (process_session), so recording never waits for the pipeline. stop()
// lets the running job finish and leaves queued ones (their status stays
// "recorded": the next start processes them). Thread-safe.
#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include "daemon/graph/node.hpp"

namespace wandrec::daemon {

class ProcessingWorker final : public Node {
 public:
  using Job = std::function<void(const std::string& id)>;
  explicit ProcessingWorker(Job job);
  ~ProcessingWorker() override;
  ProcessingWorker(const ProcessingWorker&) = delete;
  ProcessingWorker& operator=(const ProcessingWorker&) = delete;

  void enqueue(const std::string& id);
  // Queued plus running jobs.
  std::size_t busy() const;
  std::string_view name() const override { return "processing worker"; }
  void stop() override;

 private:
  void run();
  Job job_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> queue_;
  bool running_job_ = false;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace wandrec::daemon
