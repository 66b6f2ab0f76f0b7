# wandrecd and its library. The daemon is the only module that links all others.
# daemon/net/ (wandrec_net: upload protocol, outbox, uploader, receiver) is its own library.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/net/CMakeLists.txt)
  add_subdirectory(net)
endif()

# Hardware-free core of the recorder: journal, take state machine.
add_library(wandrec_daemon_core
  crc32.cpp
  journal.cpp
  take_machine.cpp
)
target_link_libraries(wandrec_daemon_core PUBLIC wandrec_common wandrec_drivers Eigen3::Eigen)

add_executable(wandrecd wandrecd_main.cpp)
target_link_libraries(wandrecd PRIVATE CLI11::CLI11)
