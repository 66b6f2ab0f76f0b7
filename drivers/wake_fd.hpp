#pragma once
// An eventfd that lets stop() wake a capture/reader thread blocked in
// poll(): the thread polls fd() beside its device, stop() calls signal(),
// joins, then drain() resets it for a later start(). Owns the descriptor.
namespace wandrec::drivers {

class WakeFd {
 public:
  WakeFd();  // throws std::runtime_error when no eventfd can be made
  ~WakeFd();
  WakeFd(const WakeFd&) = delete;
  WakeFd& operator=(const WakeFd&) = delete;

  int fd() const { return fd_; }
  void signal();
  void drain();

 private:
  int fd_;
};

}  // namespace wandrec::drivers
