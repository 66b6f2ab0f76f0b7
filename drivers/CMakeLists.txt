# Capture and input back ends behind the interfaces of frame.hpp and
# event_source.hpp. wandrec_drivers holds the interfaces and the replay
# sources (files only); each hardware API gets its own library, in exactly one
# subfolder, so that nothing else links it.
add_library(wandrec_drivers
  frame.cpp
)
target_link_libraries(wandrec_drivers PUBLIC Threads::Threads)
