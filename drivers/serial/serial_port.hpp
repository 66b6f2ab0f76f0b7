// SPDX-License-Identifier: MIT
#pragma once
// SerialPort: a LinkPort on a real UART through libserialport (8N1, no flow
// control, the configured baud). libserialport refuses pseudo-terminals
// (docs/serial.md), so tests use FdPort and this class is exercised by the
// HIL test on a QEMU guest's 16550. /dev/serial/by-id/... links are resolved
// before libserialport sees the name. Used by one thread at a time.
#include <memory>
#include <string>

#include "drivers/serial/link_port.hpp"
#include "drivers/serial/wand_link_source.hpp"

struct sp_port;

namespace wandrec::drivers {

class SerialPort final : public LinkPort {
 public:
  SerialPort(std::string path, int baud);
  ~SerialPort() override;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  int open() override;
  void close() override;
  std::string describe() const override;

 private:
  std::string path_;
  int baud_;
  sp_port* port_ = nullptr;
};

// The daemon's serial wand link: WandLinkEventSource on a SerialPort.
std::unique_ptr<WandLinkEventSource> make_serial_event_source(SerialOptions options);

}  // namespace wandrec::drivers
