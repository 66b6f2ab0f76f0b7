// SPDX-License-Identifier: MIT
#include "drivers/serial/serial_port.hpp"

#include <fcntl.h>
#include <libserialport.h>

#include <filesystem>
#include <stdexcept>

namespace wandrec::drivers {
namespace {

std::string sp_message(sp_return r) {
  if (r == SP_ERR_FAIL) {
    char* m = sp_last_error_message();
    std::string s = m ? m : "unknown failure";
    sp_free_error_message(m);
    return s;
  }
  switch (r) {
    case SP_ERR_ARG: return "invalid argument (no such serial device?)";
    case SP_ERR_MEM: return "out of memory";
    case SP_ERR_SUPP: return "not supported by this port";
    default: return "error " + std::to_string(static_cast<int>(r));
  }
}

void check(sp_return r, const std::string& path, const char* what) {
  if (r < 0) throw std::runtime_error(path + ": " + what + ": " + sp_message(r));
}

}  // namespace

SerialPort::SerialPort(std::string path, int baud) : path_(std::move(path)), baud_(baud) {}

SerialPort::~SerialPort() {
  close();
}

int SerialPort::open() {
  close();
  // libserialport looks the name up in /sys/class/tty: give it the real node.
  std::error_code ec;
  const auto real = std::filesystem::canonical(path_, ec);
  if (ec) throw std::runtime_error(path_ + ": " + ec.message());
  try {
    check(sp_get_port_by_name(real.c_str(), &port_), path_, "sp_get_port_by_name");
    check(sp_open(port_, SP_MODE_READ_WRITE), path_, "sp_open");
    check(sp_set_baudrate(port_, baud_), path_, "baud rate");
    check(sp_set_bits(port_, 8), path_, "data bits");
    check(sp_set_parity(port_, SP_PARITY_NONE), path_, "parity");
    check(sp_set_stopbits(port_, 1), path_, "stop bits");
    check(sp_set_flowcontrol(port_, SP_FLOWCONTROL_NONE), path_, "flow control");
    int fd = -1;
    check(sp_get_port_handle(port_, &fd), path_, "port handle");
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) < 0) {
      throw std::runtime_error(path_ + ": cannot make the port non-blocking");
    }
    return fd;
  } catch (...) {
    close();
    throw;
  }
}

void SerialPort::close() {
  if (!port_) return;
  sp_close(port_);  // fails harmlessly when it was never opened
  sp_free_port(port_);
  port_ = nullptr;
}

std::string SerialPort::describe() const {
  return "serial port " + path_;
}

std::unique_ptr<WandLinkEventSource> make_serial_event_source(SerialOptions options) {
  auto port = std::make_unique<SerialPort>(options.port, options.baud);
  return std::make_unique<WandLinkEventSource>(std::move(port), std::move(options));
}

}  // namespace wandrec::drivers
