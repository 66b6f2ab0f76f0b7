# wandrec_v4l2: V4L2 capture (mmap streaming, poll loop, reopen on loss) and
# the pure pixel conversions to luma (YUYV, NV12, MJPEG via libjpeg-turbo).
add_library(wandrec_v4l2
  pixel_convert.cpp
  v4l2_options.cpp
  v4l2_source.cpp
)
target_include_directories(wandrec_v4l2 SYSTEM PRIVATE ${V4L2_INCLUDE_DIR})
target_link_libraries(wandrec_v4l2 PUBLIC wandrec_drivers wandrec_common
                      PRIVATE PkgConfig::LIBJPEG spdlog::spdlog)
