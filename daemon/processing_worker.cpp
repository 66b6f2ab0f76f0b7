// SPDX-License-Identifier: MIT
#include "daemon/processing_worker.hpp"

namespace wandrec::daemon {

ProcessingWorker::ProcessingWorker(Job job) : job_(std::move(job)) {
  thread_ = std::thread([this] { run(); });
}

ProcessingWorker::~ProcessingWorker() {
  stop();
}

void ProcessingWorker::enqueue(const std::string& id) {
  {
    std::lock_guard lock(mu_);
    for (const auto& q : queue_) {
      if (q == id) return;
    }
    queue_.push_back(id);
  }
  cv_.notify_all();
}

std::size_t ProcessingWorker::busy() const {
  std::lock_guard lock(mu_);
  return queue_.size() + (running_job_ ? 1 : 0);
}

void ProcessingWorker::stop() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void ProcessingWorker::run() {
  std::unique_lock lock(mu_);
  while (true) {
    cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    const std::string id = queue_.front();
    queue_.pop_front();
    running_job_ = true;
    lock.unlock();
    job_(id);
    lock.lock();
    running_job_ = false;
  }
}

}  // namespace wandrec::daemon
