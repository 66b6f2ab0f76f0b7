# SPDX-License-Identifier: MIT
# wandrec_tracker: AprilTag detection and cube pose, the ground-truth
# renderer and camera calibration. Depends on libapriltag, OpenCV, Eigen and
# wandrec_pipeline (for Sample); no capture hardware.
add_library(wandrec_tracker
  calibration.cpp
  camera_model.cpp
  corner_refine.cpp
  cube_model.cpp
  cube_tracker.cpp
  detector_settings.cpp
  pose_convert.cpp
  renderer.cpp
  tag_detector.cpp
  tag_family.cpp
)
target_link_libraries(wandrec_tracker PUBLIC wandrec_pipeline wandrec_common PkgConfig::APRILTAG
                      OpenCV::calib3d OpenCV::imgproc OpenCV::core)
# Writing frame images (`wandrec render`) with OpenCV's imgcodecs, in a
# library of its own: wandrecd links wandrec_tracker and must not load
# imgcodecs, which links GDAL and its chain (docs/dependencies.md).
add_library(wandrec_frame_write frame_set.cpp)
target_link_libraries(wandrec_frame_write PUBLIC OpenCV::core PRIVATE OpenCV::imgcodecs)
# The renderer casts ~10 rays per pixel: optimise it even in Debug builds so
# that tests stay fast (also under the sanitizers).
set_source_files_properties(renderer.cpp PROPERTIES COMPILE_OPTIONS "-O2" COMPILE_DEFINITIONS EIGEN_NO_DEBUG)
# The corner refinement and the weighted pose solve run on every frame of
# the daemon: unoptimised Eigen would make a Debug daemon miss real-time
# replay, so they are optimised in every build as well.
set_source_files_properties(corner_refine.cpp cube_tracker.cpp PROPERTIES COMPILE_OPTIONS "-O2"
                            COMPILE_DEFINITIONS EIGEN_NO_DEBUG)
