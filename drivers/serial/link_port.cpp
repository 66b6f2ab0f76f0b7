// SPDX-License-Identifier: MIT
#include "drivers/serial/link_port.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace wandrec::drivers {

unsigned baud_to_termios(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    case 1000000: return B1000000;
    default: return 0;
  }
}

FdPort::FdPort(std::string path, int baud) : path_(std::move(path)), baud_(baud) {}

FdPort::~FdPort() {
  close();
}

int FdPort::open() {
  close();
  int fd = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error(path_ + ": cannot open: " + std::strerror(errno));
  if (::isatty(fd)) {
    termios t{};
    if (::tcgetattr(fd, &t) != 0) {
      const int e = errno;
      ::close(fd);
      throw std::runtime_error(path_ + ": tcgetattr: " + std::strerror(e));
    }
    ::cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (unsigned speed = baud_to_termios(baud_); speed != 0) {
      ::cfsetispeed(&t, speed);
      ::cfsetospeed(&t, speed);
    }
    if (::tcsetattr(fd, TCSANOW, &t) != 0) {
      const int e = errno;
      ::close(fd);
      throw std::runtime_error(path_ + ": tcsetattr: " + std::strerror(e));
    }
  }
  fd_ = fd;
  return fd_;
}

void FdPort::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

std::string FdPort::describe() const {
  return "fd port " + path_;
}

}  // namespace wandrec::drivers
