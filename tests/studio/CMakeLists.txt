# SPDX-License-Identifier: MIT
# Tests of studio/: take discovery and path confinement, and the JSON API
# through real HTTP requests to a running server on loopback.
wandrec_add_test(NAME test_studio_api SOURCES test_studio_api.cpp test_plot_svg.cpp test_plot_figures.cpp
                 LIBS wandrec_studio wandrec_net PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                 LABELS unit)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(test_studio_api.cpp PROPERTIES COMPILE_OPTIONS -Wno-mismatched-new-delete)
endif()
add_dependencies(test_studio_api wandrec)
