# SPDX-License-Identifier: MIT
# wandrec_pipeline: the recording method of method.md as a library, the
# core: Eigen and wandrec_common_base only — no file formats, no file I/O,
# and never a hardware library, so the method runs on any machine.
add_library(wandrec_pipeline
  bezier.cpp
  discontinuities.cpp
  keyframes.cpp
  median.cpp
  metrics.cpp
  noise.cpp
  orientation.cpp
  orientation_smoothing.cpp
  outliers.cpp
  params.cpp
  process.cpp
  smoothing.cpp
  velocity.cpp
)
target_link_libraries(wandrec_pipeline PUBLIC Eigen3::Eigen wandrec_common_base)

# wandrec_pipeline_io: the pipeline's files (io/): sample and keyframe CSV,
# parameters from TOML and as JSON, report.json and write_outputs.
add_subdirectory(io)
