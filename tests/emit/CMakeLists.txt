# SPDX-License-Identifier: MIT
# Tests of emit/: the .mrs parser, file output, and execution of the emitted
# Lua (lua5.4), JavaScript (node) and glTF (Khronos validator + the spec's
# CUBICSPLINE formula); the readers of the emitted files and `wandrec inspect`.
find_program(WANDREC_LUA_EXECUTABLE NAMES lua5.4)
find_program(WANDREC_NODE_EXECUTABLE NAMES node nodejs)
find_program(WANDREC_NPM_EXECUTABLE NAMES npm)

wandrec_add_test(NAME test_emit_files SOURCES test_emit_files.cpp
                 LIBS wandrec_emit wandrec_pipeline_io nlohmann_json::nlohmann_json LABELS unit)
# The JSON Schema of NAME.json in python3-jsonschema (Debian's python3
# first: scripts/packages.txt installs the package there).
find_program(WANDREC_PYTHON3_EXECUTABLE NAMES python3 HINTS /usr/bin)
if(NOT WANDREC_PYTHON3_EXECUTABLE)
  set(WANDREC_PYTHON3_EXECUTABLE "")
endif()
wandrec_add_test(NAME test_emit_schema SOURCES test_emit_schema.cpp
                 LIBS wandrec_emit nlohmann_json::nlohmann_json LABELS unit)
add_dependencies(test_emit_schema wandrec)
target_compile_definitions(test_emit_schema PRIVATE WANDREC_PYTHON3="${WANDREC_PYTHON3_EXECUTABLE}")
wandrec_add_test(NAME test_emit_bvh SOURCES test_emit_bvh.cpp LIBS wandrec_emit LABELS unit)
wandrec_add_test(NAME test_mrscript SOURCES test_mrscript.cpp LIBS wandrec_emit LABELS unit)
wandrec_add_test(NAME test_emit_interpreters SOURCES test_emit_interpreters.cpp
                 LIBS wandrec_emit LABELS unit)
target_compile_definitions(test_emit_interpreters PRIVATE
  WANDREC_LUA="${WANDREC_LUA_EXECUTABLE}" WANDREC_NODE="${WANDREC_NODE_EXECUTABLE}")

# The glTF validator comes from npm into the build tree, once, through a
# CTest fixture that every glTF test requires (works in a fresh clone).
set(WANDREC_GLTF_VALIDATOR_VERSION 2.0.0-dev.3.10)
set(WANDREC_GLTF_VALIDATOR_PREFIX ${PROJECT_BINARY_DIR}/node-tools)
add_test(NAME emit_install_gltf_validator
         COMMAND ${CMAKE_COMMAND} -DNPM=${WANDREC_NPM_EXECUTABLE}
                 -DPREFIX=${WANDREC_GLTF_VALIDATOR_PREFIX} -DPACKAGE=gltf-validator
                 -DVERSION=${WANDREC_GLTF_VALIDATOR_VERSION}
                 -P ${PROJECT_SOURCE_DIR}/tests/support/npm_install.cmake)
set_tests_properties(emit_install_gltf_validator PROPERTIES
                     FIXTURES_SETUP gltf_validator LABELS unit TIMEOUT 300)

wandrec_add_test(NAME test_emit_gltf SOURCES test_emit_gltf.cpp
                 LIBS wandrec_emit nlohmann_json::nlohmann_json LABELS unit
                 FIXTURES_REQUIRED gltf_validator)
target_compile_definitions(test_emit_gltf PRIVATE
  WANDREC_NODE="${WANDREC_NODE_EXECUTABLE}"
  WANDREC_GLTF_VALIDATOR_PREFIX="${WANDREC_GLTF_VALIDATOR_PREFIX}")

# three.js for the consumer test, into its own prefix (an npm install into
# the validator's prefix would remove the validator).
set(WANDREC_THREE_PREFIX ${PROJECT_BINARY_DIR}/node-tools/three)
add_test(NAME emit_install_three
         COMMAND ${CMAKE_COMMAND} -DNPM=${WANDREC_NPM_EXECUTABLE}
                 -DPREFIX=${WANDREC_THREE_PREFIX} -DPACKAGE=three -DVERSION=0.187.0
                 -P ${PROJECT_SOURCE_DIR}/tests/support/npm_install.cmake)
set_tests_properties(emit_install_three PROPERTIES FIXTURES_SETUP three LABELS unit TIMEOUT 300)
# Debian's blender (scripts/packages.txt); the test fails under CI=true
# without it.
find_program(WANDREC_BLENDER_EXECUTABLE NAMES blender)
if(NOT WANDREC_BLENDER_EXECUTABLE)
  set(WANDREC_BLENDER_EXECUTABLE "")
endif()

# `wandrec process --emit` through the built CLI.
wandrec_add_test(NAME test_emit_consumers SOURCES test_emit_consumers.cpp
                 LIBS wandrec_emit wandrec_pipeline_io nlohmann_json::nlohmann_json LABELS unit
                 FIXTURES_REQUIRED three)
add_dependencies(test_emit_consumers wandrec)
target_compile_definitions(test_emit_consumers PRIVATE
  WANDREC_NODE="${WANDREC_NODE_EXECUTABLE}" WANDREC_THREE_PREFIX="${WANDREC_THREE_PREFIX}"
  WANDREC_BLENDER="${WANDREC_BLENDER_EXECUTABLE}")
wandrec_add_test(NAME test_emit_cli SOURCES test_emit_cli.cpp
                 LIBS wandrec_emit wandrec_pipeline_io nlohmann_json::nlohmann_json LABELS unit)
add_dependencies(test_emit_cli wandrec)
wandrec_add_test(NAME test_emit_inspect SOURCES test_emit_inspect.cpp
                 LIBS wandrec_pipeline_io nlohmann_json::nlohmann_json LABELS unit)
add_dependencies(test_emit_inspect wandrec)
wandrec_add_test(NAME test_emit_reader SOURCES test_emit_reader.cpp
                 LIBS wandrec_emit nlohmann_json::nlohmann_json LABELS unit)
