# SPDX-License-Identifier: MIT
wandrec_add_test(NAME test_daemon_core SOURCES test_journal.cpp test_take_machine.cpp
                 test_take_record.cpp test_take_samples.cpp
                 LIBS wandrec_daemon_core LABELS unit)
wandrec_add_test(NAME test_replay SOURCES test_replay_sources.cpp test_frame_image.cpp
                 LIBS wandrec_replay OpenCV::imgcodecs OpenCV::core PkgConfig::LIBPNG LABELS unit)
wandrec_add_test(NAME test_daemon SOURCES test_config.cpp test_control.cpp test_graph.cpp test_led_state.cpp
                 test_session_processor.cpp test_session_store.cpp
                 LIBS wandrec_daemon LABELS unit)

# wandrecd loads neither OpenCV's imgcodecs nor GDAL and the chain it
# links (GDCM, PROJ, Poppler, Xerces, ...), which would hold most of its
# memory (docs/tracking.md); ldd cannot list a cross-built program.
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME daemon_loads_no_image_codecs
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:wandrecd> -DMUST=libopencv_core
                   "-DMUST_NOT=libopencv_imgcodecs|libgdal|libgdcm|libproj|libpoppler|libxerces"
                   -P ${PROJECT_SOURCE_DIR}/tests/support/check_libraries.cmake)
  set_tests_properties(daemon_loads_no_image_codecs PROPERTIES LABELS unit)
endif()
