# wandrecd and its library. The daemon is the only module that links all others.
# daemon/net/ (wandrec_net: upload protocol, outbox, uploader, receiver) is its own library.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/net/CMakeLists.txt)
  add_subdirectory(net)
endif()
add_executable(wandrecd wandrecd_main.cpp)
target_link_libraries(wandrecd PRIVATE CLI11::CLI11)
