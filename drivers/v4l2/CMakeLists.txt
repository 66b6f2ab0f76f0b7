# SPDX-License-Identifier: MIT
# wandrec_v4l2: V4L2 capture (mmap streaming, poll loop, reopen on loss);
# frames go to luma through drivers/luma.hpp.
add_library(wandrec_v4l2
  v4l2_options.cpp
  v4l2_backend.cpp
  v4l2_source.cpp
)
target_include_directories(wandrec_v4l2 SYSTEM PRIVATE ${V4L2_INCLUDE_DIR})
target_link_libraries(wandrec_v4l2 PUBLIC wandrec_drivers wandrec_common PRIVATE spdlog::spdlog)
