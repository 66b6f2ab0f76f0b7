# SPDX-License-Identifier: MIT
# wandrec_emit: turns a keyframe result into files an MR server runs or loads
# (.mrs framework script with its reference parser/evaluator, Lua, JS, glTF,
# JSON, CSV), and the readers of the emitted files (reader.hpp, for
# `wandrec inspect`). Depends on wandrec_pipeline, wandrec_pipeline_io (the CSV
# layouts) and nlohmann-json; no hardware.
add_library(wandrec_emit
  emit.cpp
  bvh_writer.cpp
  gltf_writer.cpp
  js_writer.cpp
  lua_writer.cpp
  mrs_parser.cpp
  mrs_writer.cpp
  reader.cpp
  reader_bvh.cpp
  reader_gltf.cpp
  reader_json.cpp
  table_writer.cpp
  text.cpp
)
target_link_libraries(wandrec_emit PUBLIC wandrec_pipeline wandrec_common
                                   PRIVATE wandrec_pipeline_io nlohmann_json::nlohmann_json)
