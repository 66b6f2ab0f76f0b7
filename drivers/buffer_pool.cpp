// SPDX-License-Identifier: MIT
#include "drivers/buffer_pool.hpp"

#include <mutex>

namespace wandrec::drivers {

// Held by the pool and by every buffer it handed out, so a buffer released
// after the pool is gone still has a home (or is freed with it).
struct BufferPool::Shared {
  mutable std::mutex mutex;
  std::vector<std::unique_ptr<std::vector<std::uint8_t>>> idle;
  std::size_t max_idle = 0;
  std::size_t allocated = 0;

  void give_back(std::vector<std::uint8_t>* buffer) {
    std::unique_ptr<std::vector<std::uint8_t>> owned(buffer);
    std::lock_guard lock(mutex);
    if (idle.size() < max_idle) idle.push_back(std::move(owned));
  }
};

BufferPool::BufferPool(std::size_t max_idle) : shared_(std::make_shared<Shared>()) {
  shared_->max_idle = max_idle;
}

std::shared_ptr<std::vector<std::uint8_t>> BufferPool::take(std::size_t size) {
  std::unique_ptr<std::vector<std::uint8_t>> buffer;
  {
    std::lock_guard lock(shared_->mutex);
    if (!shared_->idle.empty()) {
      buffer = std::move(shared_->idle.back());
      shared_->idle.pop_back();
    } else {
      ++shared_->allocated;
    }
  }
  if (!buffer) buffer = std::make_unique<std::vector<std::uint8_t>>();
  buffer->resize(size);
  std::shared_ptr<Shared> home = shared_;
  return {buffer.release(), [home](std::vector<std::uint8_t>* b) { home->give_back(b); }};
}

std::size_t BufferPool::idle() const {
  std::lock_guard lock(shared_->mutex);
  return shared_->idle.size();
}

std::size_t BufferPool::allocated() const {
  std::lock_guard lock(shared_->mutex);
  return shared_->allocated;
}

}  // namespace wandrec::drivers
