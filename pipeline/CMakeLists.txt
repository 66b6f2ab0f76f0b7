# SPDX-License-Identifier: MIT
# wandrec_pipeline: the recording method of method.md as a library.
# Depends on Eigen (and toml++/nlohmann-json for its file formats) only:
# no hardware library may ever be linked here.
add_library(wandrec_pipeline
  bezier.cpp
  csv.cpp
  keyframes.cpp
  metrics.cpp
  orientation.cpp
  orientation_smoothing.cpp
  outliers.cpp
  params.cpp
  process.cpp
  smoothing.cpp
  velocity.cpp
)
target_link_libraries(wandrec_pipeline PUBLIC Eigen3::Eigen wandrec_common nlohmann_json::nlohmann_json)
