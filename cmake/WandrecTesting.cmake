# SPDX-License-Identifier: MIT
find_package(GTest CONFIG QUIET)
if(NOT TARGET GTest::gtest_main OR NOT TARGET GTest::gmock)
  message(FATAL_ERROR "GoogleTest not found: apt-get install libgtest-dev libgmock-dev (or run scripts/bootstrap)")
endif()

# wandrec_add_test(NAME name SOURCES ... LIBS ... LABELS unit|integration|hil [TIMEOUT s]
#                  [FIXTURES_REQUIRED fixture])
# One GoogleTest executable; each TEST() becomes a CTest test carrying the labels.
# Tests find shipped data through WANDREC_SOURCE_DIR and build outputs through
# WANDREC_BINARY_DIR (compile definitions), never through the working directory,
# and start the project's programs with tests/support/programs.hpp.
function(wandrec_add_test)
  cmake_parse_arguments(T "" "NAME;TIMEOUT;FIXTURES_REQUIRED" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 120)
  endif()
  add_executable(${T_NAME} ${T_SOURCES})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gmock GTest::gtest_main)
  # tests/support/programs.hpp starts the project's programs through it
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR "|" _emulator)
  target_compile_definitions(${T_NAME} PRIVATE WANDREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                               WANDREC_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                               WANDREC_TEST_EMULATOR="${_emulator}")
  set(_props LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
  if(T_FIXTURES_REQUIRED)
    list(APPEND _props FIXTURES_REQUIRED ${T_FIXTURES_REQUIRED})
  endif()
  gtest_discover_tests(${T_NAME} DISCOVERY_TIMEOUT 60 PROPERTIES ${_props})
endfunction()
