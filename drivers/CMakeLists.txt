# SPDX-License-Identifier: MIT
# Capture and input back ends behind the interfaces of frame.hpp and
# event_source.hpp. wandrec_drivers holds the interfaces and what every back
# end shares (luma conversion, buffer pool, clock, stop signal); each
# subfolder is one back end and its own library (wandrec_replay,
# wandrec_v4l2, wandrec_libcamera, wandrec_gpio, wandrec_serial), the one
# place its hardware API is used.
add_library(wandrec_drivers
  backend.cpp
  buffer_pool.cpp
  clock.cpp
  frame.cpp
  jpeg.cpp
  luma.cpp
  stop_signal.cpp
)
target_link_libraries(wandrec_drivers PUBLIC Threads::Threads wandrec_common PRIVATE PkgConfig::LIBJPEG)

add_subdirectory(replay)
add_subdirectory(v4l2)
add_subdirectory(libcamera)
add_subdirectory(gpio)
add_subdirectory(serial)

# wandrec_backends: the registry of every back end above (registry.hpp).
add_library(wandrec_backends registry.cpp)
target_link_libraries(wandrec_backends PUBLIC wandrec_replay wandrec_v4l2 wandrec_libcamera
                      wandrec_gpio wandrec_serial)
