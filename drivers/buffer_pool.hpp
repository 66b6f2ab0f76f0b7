// SPDX-License-Identifier: MIT
#pragma once
// BufferPool: reusable byte buffers for frames a back end converts (luma of
// YUYV, RGB, MJPEG). take() hands out a buffer as a shared_ptr; when the last
// holder (usually a Frame's keepalive) lets go, the buffer goes back to the
// pool instead of being freed, so steady capture allocates nothing.
//
// Threads: take() and the return of a buffer may run on any thread. Buffers
// still held when the pool is destroyed are freed by their last holder.
// At most `max_idle` returned buffers are kept; a sink that hoards frames
// makes the pool allocate, never wait.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace wandrec::drivers {

class BufferPool {
 public:
  explicit BufferPool(std::size_t max_idle = 8);

  // A buffer of `size` bytes (contents unspecified) that no one else holds.
  std::shared_ptr<std::vector<std::uint8_t>> take(std::size_t size);

  std::size_t idle() const;       // buffers waiting in the pool
  std::size_t allocated() const;  // buffers ever created by take()

 private:
  struct Shared;
  std::shared_ptr<Shared> shared_;
};

}  // namespace wandrec::drivers
