# SPDX-License-Identifier: MIT
# wandrec — recorder daemon for a handheld AprilTag-cube wand.
# Top-level build: options, dependencies, then one subdirectory per module.
cmake_minimum_required(VERSION 3.25)
# Licence: MIT (LICENSE; why in docs/dependencies.md).
project(wandrec VERSION 0.1.0
        DESCRIPTION "Recorder daemon for a handheld AprilTag-cube wand (MIT licence)"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(WANDREC_WITH_LIBCAMERA "Build the libcamera capture back end" ON)
option(WANDREC_WITH_GPIOD "Build the GPIO (libgpiod) button/LED back end" ON)
option(WANDREC_WITH_SERIALPORT "Build the serial (libserialport) wand-link back end" ON)
option(WANDREC_WERROR "Treat compiler warnings as errors" OFF)
option(WANDREC_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(WANDREC_BUILD_TESTS "Build the tests" ON)
option(WANDREC_BUILD_BENCH "Build the benchmarks" ON)
# libFuzzer targets of tests/fuzz (clang only; the `fuzz` preset, docs/testing.md).
option(WANDREC_FUZZ "Build the libFuzzer targets, everything instrumented for them" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(WandrecWarnings)
include(WandrecDependencies)

# Every module includes headers by their path from the top: "pipeline/sample.hpp".
include_directories(${CMAKE_CURRENT_SOURCE_DIR})
configure_file(cmake/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/wandrec/version.hpp @ONLY)
include_directories(${CMAKE_CURRENT_BINARY_DIR}/generated)

if(WANDREC_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  include(WandrecTesting)
endif()

add_subdirectory(common)     # atomic files, number format, strict TOML reading
add_subdirectory(pipeline)   # the method: samples -> keyframes -> curve (no hardware)
add_subdirectory(emit)       # keyframes -> framework script, Lua, JS, glTF, JSON, CSV
add_subdirectory(tracker)    # AprilTag cube tracking, renderer, calibration
add_subdirectory(drivers)    # frame/event source interfaces + replay, V4L2, libcamera, GPIO, serial
add_subdirectory(daemon)     # wandrecd: recorder, journal, uploader, control socket
add_subdirectory(studio)     # the authoring studio: HTTP server + JSON API + page
add_subdirectory(tools)      # the wandrec CLI
if(WANDREC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(WANDREC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
include(WandrecPackaging)    # install layout, man pages, the Debian package (docs/packaging.md)
