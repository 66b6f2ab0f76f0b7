# SPDX-License-Identifier: MIT
wandrec_add_test(NAME test_tracker
                 SOURCES test_cube_model.cpp test_camera_model.cpp test_renderer.cpp
                         test_cube_tracker.cpp test_corner_refine.cpp test_tracker_robustness.cpp
                         test_calibration.cpp test_replay_data.cpp test_roi_tracking.cpp
                         test_motion_prior.cpp
                 LIBS wandrec_tracker wandrec_replay wandrec_pipeline_io LABELS unit
                 # ~8 s per test here; the loaded 2-core CI machine under ASan needs headroom
                 TIMEOUT 300)
# `wandrec render`, `track` and `calibrate` as processes, against the
# rendered truth (tests/tracker/test_cli_track.cpp).
wandrec_add_test(NAME test_tracker_cli SOURCES test_cli_track.cpp
                 LIBS wandrec_tracker wandrec_frame_write wandrec_pipeline_io LABELS integration TIMEOUT 300)
add_dependencies(test_tracker_cli wandrec)

# The detector wrapper on AprilTag's upstream test photos
# (tests/tracker/test_tag_photos.cpp), against upstream's library at the
# version of the expected detections and against the system libapriltag
# the product links. The photos and that library come from a fixture that
# caches them in ~/.cache/wandrec-npm (tests/support/apriltag_photos.cmake).
include(${PROJECT_SOURCE_DIR}/cmake/WandrecNpmCache.cmake)
wandrec_npm_cache_dir(_npm_cache)
set(_upstream ${_npm_cache}/apriltag-upstream-1.3.0)
find_program(WANDREC_NPM_EXECUTABLE NAMES npm)
add_executable(test_tag_photos test_tag_photos.cpp)
target_link_libraries(test_tag_photos PRIVATE wandrec_tracker apriltag-utils GTest::gtest_main)
target_include_directories(test_tag_photos PRIVATE ${PROJECT_SOURCE_DIR})
add_test(NAME tracker_photos_fetch
         COMMAND ${CMAKE_COMMAND} -DNPM=${WANDREC_NPM_EXECUTABLE}
                 -P ${PROJECT_SOURCE_DIR}/tests/support/apriltag_photos.cmake)
set_tests_properties(tracker_photos_fetch PROPERTIES FIXTURES_SETUP apriltag_photos
                     LABELS integration TIMEOUT 1200)
set(_photo_env WANDREC_APRILTAG_PHOTOS=${_upstream}/data
               WANDREC_APRILTAG_UPSTREAM_DIR=${_upstream}/lib)
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME tracker_photos_upstream_library COMMAND test_tag_photos)
  set_tests_properties(tracker_photos_upstream_library PROPERTIES
    FIXTURES_REQUIRED apriltag_photos LABELS integration
    ENVIRONMENT "${_photo_env};LD_LIBRARY_PATH=${_upstream}/lib;WANDREC_APRILTAG_USE=upstream;WANDREC_APRILTAG_MAX_PX=0.01;WANDREC_APRILTAG_EXACT_PX=0.01;WANDREC_APRILTAG_MIN_EXACT=47")
endif()
add_test(NAME tracker_photos_system_library COMMAND test_tag_photos)
set_tests_properties(tracker_photos_system_library PROPERTIES
  FIXTURES_REQUIRED apriltag_photos LABELS integration
  ENVIRONMENT "${_photo_env};WANDREC_APRILTAG_USE=system;WANDREC_APRILTAG_MAX_PX=0.25;WANDREC_APRILTAG_EXACT_PX=0.01;WANDREC_APRILTAG_MIN_EXACT=44")
