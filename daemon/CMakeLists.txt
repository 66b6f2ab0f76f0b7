# wandrecd and its library. The daemon is the only module that links all others.
add_executable(wandrecd wandrecd_main.cpp)
target_link_libraries(wandrecd PRIVATE CLI11::CLI11)
