# SPDX-License-Identifier: MIT
# wandrec_studio: the authoring studio's HTTP server and JSON API over the
# pipeline (docs/studio.md), and the page it serves (web/ + vendored npm
# libraries, copied into <build>/share/wandrec/studio and installed into
# <prefix>/share/wandrec/studio).
add_library(wandrec_studio takes.cpp api_json.cpp push.cpp server.cpp plot_svg.cpp)
target_link_libraries(wandrec_studio PUBLIC wandrec_pipeline_io wandrec_emit wandrec_net
                                     nlohmann_json::nlohmann_json PRIVATE PkgConfig::HTTPLIB)
# GCC 12 at -O2 reports a false -Wmismatched-new-delete inside Asio's
# coroutine frames, which the uploader's header brings in.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(push.cpp PROPERTIES COMPILE_OPTIONS -Wno-mismatched-new-delete)
endif()

# The page: our modules from web/, three.js and uPlot from npm (pinned,
# verified by SHA-256, cached in ~/.cache/wandrec-npm), no CDN, no bundler.
set(WANDREC_STUDIO_WEB_DIR ${PROJECT_BINARY_DIR}/share/wandrec/studio)
include(${CMAKE_CURRENT_SOURCE_DIR}/vendor.cmake)
wandrec_vendor_npm(three 0.187.0
  ff540832ded0cfe919764d24a3d88f3e2a05f23303f876423e4f893841e90728
  LICENSE build/three.module.js build/three.core.js examples/jsm/controls/OrbitControls.js)
wandrec_vendor_npm(uplot 1.6.32
  4b8a8191e425658e3ea8c8c1314b0fc679c861ee3a1af2b20c7b16ba50b5133d
  LICENSE dist/uPlot.esm.js dist/uPlot.min.css)

file(GLOB WANDREC_STUDIO_WEB_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*)
set(_copied)
foreach(f ${WANDREC_STUDIO_WEB_FILES})
  get_filename_component(_name ${f} NAME)
  add_custom_command(OUTPUT ${WANDREC_STUDIO_WEB_DIR}/${_name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${WANDREC_STUDIO_WEB_DIR}/${_name}
                     DEPENDS ${f} VERBATIM)
  list(APPEND _copied ${WANDREC_STUDIO_WEB_DIR}/${_name})
endforeach()
add_custom_target(wandrec_studio_web ALL DEPENDS ${_copied})
add_dependencies(wandrec_studio wandrec_studio_web)
target_compile_definitions(wandrec_studio PUBLIC
  WANDREC_STUDIO_BUILD_WEB_DIR="${WANDREC_STUDIO_WEB_DIR}")
install(DIRECTORY ${WANDREC_STUDIO_WEB_DIR}/ DESTINATION share/wandrec/studio)
