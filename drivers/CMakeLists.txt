# Capture and input back ends behind the interfaces of frame.hpp and
# event_source.hpp. wandrec_drivers holds the interfaces; each subfolder is
# one back end and its own library (wandrec_replay, wandrec_v4l2,
# wandrec_libcamera, wandrec_gpio, wandrec_serial), the one place its
# hardware API is used.
add_library(wandrec_drivers
  clock.cpp
  frame.cpp
  stop_signal.cpp
)
target_link_libraries(wandrec_drivers PUBLIC Threads::Threads)

foreach(backend replay v4l2 libcamera gpio serial)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${backend}/CMakeLists.txt)
    add_subdirectory(${backend})
  endif()
endforeach()
