// SPDX-License-Identifier: MIT
#pragma once
// A byte-stream port the wand link is read from, and the plain-fd port.
//
// LinkPort is what WandLinkEventSource reopens after the peer vanished: open()
// returns a non-blocking, pollable fd that the port owns until close().
// FdPort opens a path with open(2) — a tty, a pseudo-terminal slave, a FIFO —
// and, when it is a terminal, puts it in raw 8N1 mode at the given baud.
// SerialPort (serial_port.hpp) is the libserialport one for real UARTs.
// A port is used by one thread at a time (the source's reader thread).
#include <string>

namespace wandrec::drivers {

class LinkPort {
 public:
  virtual ~LinkPort() = default;
  // Opens the port; throws std::runtime_error naming the port and the cause.
  virtual int open() = 0;
  // Closes the fd returned by open(); harmless when not open.
  virtual void close() = 0;
  virtual std::string describe() const = 0;
};

class FdPort final : public LinkPort {
 public:
  explicit FdPort(std::string path, int baud = 115200);
  ~FdPort() override;
  FdPort(const FdPort&) = delete;
  FdPort& operator=(const FdPort&) = delete;

  int open() override;
  void close() override;
  std::string describe() const override;

 private:
  std::string path_;
  int baud_;
  int fd_ = -1;
};

// termios speed constant for a baud rate (B115200 for 115200), or 0 when the
// rate has none.
unsigned baud_to_termios(int baud);

}  // namespace wandrec::drivers
