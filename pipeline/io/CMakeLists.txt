# SPDX-License-Identifier: MIT
# wandrec_pipeline_io: the pipeline's file formats on top of the core
# (docs/formats.md). Depends on wandrec_common (CSV rows, TOML, atomic
# files) and nlohmann-json.
add_library(wandrec_pipeline_io csv.cpp params_io.cpp report.cpp)
target_link_libraries(wandrec_pipeline_io PUBLIC wandrec_pipeline wandrec_common
                      nlohmann_json::nlohmann_json)
