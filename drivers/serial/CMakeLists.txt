# SPDX-License-Identifier: MIT
# wandrec_serial: the wand-link protocol (pure parser), the reader source on
# any byte-stream fd, and — with WANDREC_WITH_SERIALPORT — the libserialport
# port for real UARTs. docs/serial.md describes the protocol.
add_library(wandrec_serial
  wand_link.cpp
  serial_backend.cpp
  link_port.cpp
  wand_link_source.cpp
  serial_config.cpp
)
target_link_libraries(wandrec_serial PUBLIC wandrec_drivers wandrec_common PRIVATE spdlog::spdlog)
if(WANDREC_WITH_SERIALPORT)
  target_sources(wandrec_serial PRIVATE serial_port.cpp)
  target_link_libraries(wandrec_serial PRIVATE PkgConfig::SERIALPORT)
  target_compile_definitions(wandrec_serial PUBLIC WANDREC_HAVE_SERIALPORT=1)
endif()
