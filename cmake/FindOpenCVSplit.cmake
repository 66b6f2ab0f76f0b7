# SPDX-License-Identifier: MIT
# Find module for Debian's split OpenCV packages (libopencv-core-dev,
# -imgproc-dev, -calib3d-dev, -imgcodecs-dev), which ship no CMake config.
# Defines imported targets OpenCV::core, OpenCV::imgproc, OpenCV::calib3d,
# OpenCV::imgcodecs.
find_path(OpenCVSplit_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
set(_wandrec_cv_pkgs core libopencv-core-dev imgproc libopencv-imgproc-dev
    calib3d libopencv-calib3d-dev imgcodecs libopencv-imgcodecs-dev)
if(NOT OpenCVSplit_INCLUDE_DIR)
  message(FATAL_ERROR "OpenCV headers not found: apt-get install libopencv-core-dev (or run scripts/bootstrap)")
endif()
while(_wandrec_cv_pkgs)
  list(POP_FRONT _wandrec_cv_pkgs _mod _deb)
  find_library(OpenCVSplit_${_mod}_LIBRARY opencv_${_mod})
  if(NOT OpenCVSplit_${_mod}_LIBRARY)
    message(FATAL_ERROR "OpenCV ${_mod} not found: apt-get install ${_deb} (or run scripts/bootstrap)")
  endif()
  if(NOT TARGET OpenCV::${_mod})
    add_library(OpenCV::${_mod} UNKNOWN IMPORTED)
    set_target_properties(OpenCV::${_mod} PROPERTIES IMPORTED_LOCATION ${OpenCVSplit_${_mod}_LIBRARY}
                          INTERFACE_INCLUDE_DIRECTORIES ${OpenCVSplit_INCLUDE_DIR})
  endif()
endwhile()
set_property(TARGET OpenCV::imgproc PROPERTY INTERFACE_LINK_LIBRARIES OpenCV::core)
set_property(TARGET OpenCV::calib3d PROPERTY INTERFACE_LINK_LIBRARIES OpenCV::imgproc OpenCV::core)
set_property(TARGET OpenCV::imgcodecs PROPERTY INTERFACE_LINK_LIBRARIES OpenCV::imgproc OpenCV::core)
set(OpenCVSplit_FOUND TRUE)
