# SPDX-License-Identifier: MIT
# wandrec_libcamera: option parsing always; the libcamera (0.0.3 API, version
# differences in libcamera_compat.hpp) capture source with WANDREC_WITH_LIBCAMERA.
add_library(wandrec_libcamera libcamera_backend.cpp libcamera_options.cpp)
target_link_libraries(wandrec_libcamera PUBLIC wandrec_drivers wandrec_common)
if(WANDREC_WITH_LIBCAMERA)
  target_sources(wandrec_libcamera PRIVATE libcamera_source.cpp)
  target_link_libraries(wandrec_libcamera PRIVATE PkgConfig::LIBCAMERA spdlog::spdlog)
  target_compile_definitions(wandrec_libcamera PUBLIC WANDREC_HAVE_LIBCAMERA=1)
endif()
