# wandrec_tracker: AprilTag detection and cube pose; renderer and calibration.
# Depends on libapriltag, OpenCV, Eigen and wandrec_pipeline (for Sample); no
# capture hardware. Until the tracker lands this is an interface target.
add_library(wandrec_tracker INTERFACE)
target_link_libraries(wandrec_tracker INTERFACE wandrec_pipeline PkgConfig::APRILTAG OpenCV::calib3d)
