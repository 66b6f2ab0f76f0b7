# SPDX-License-Identifier: MIT
# wandrec_replay: frame and button sources that read recorded files
# (frames.csv + images, events.csv). The only hardware-free back end; used by
# the demo, CI and every integration test.
add_library(wandrec_replay
  frame_image.cpp
  frame_list.cpp
  replay_backend.cpp
  replay_clock.cpp
  replay_event_source.cpp
  replay_frame_source.cpp
)
# Images are decoded with libpng and (through wandrec_drivers) libjpeg-turbo,
# not OpenCV's imgcodecs: the daemon links this library, and imgcodecs
# would load GDAL and its chain into it (docs/dependencies.md).
target_link_libraries(wandrec_replay PUBLIC wandrec_drivers wandrec_common_base
                                     PRIVATE PkgConfig::LIBPNG)
