# SPDX-License-Identifier: MIT
# Driver unit tests: pure parts (wand-link parser, debounce, LED patterns,
# luma conversion and buffer pool, option parsing) and the fd transport over a pty. The
# hardware paths themselves are exercised by tests/hil.
wandrec_add_test(NAME test_wand_link SOURCES test_wand_link.cpp test_wand_link_source.cpp
                 LIBS wandrec_serial wandrec_common LABELS unit)
wandrec_add_test(NAME test_gpio_logic SOURCES test_gpio_logic.cpp
                 LIBS wandrec_gpio wandrec_common LABELS unit)
wandrec_add_test(NAME test_luma SOURCES test_luma.cpp
                 LIBS wandrec_drivers PkgConfig::LIBJPEG LABELS unit)
wandrec_add_test(NAME test_v4l2_options SOURCES test_v4l2_options.cpp
                 LIBS wandrec_v4l2 wandrec_common LABELS unit)
wandrec_add_test(NAME test_registry SOURCES test_registry.cpp
                 LIBS wandrec_backends wandrec_common LABELS unit)
wandrec_add_test(NAME test_libcamera_options SOURCES test_libcamera_options.cpp
                 LIBS wandrec_libcamera wandrec_common LABELS unit)

# libFuzzer target for the wand-link parser: clang only; a gcc build ignores
# the option. The parser is compiled into the target with the fuzzer's
# instrumentation; a short smoke run is a ctest (label unit).
option(WANDREC_FUZZ "Build libFuzzer targets (clang only)" OFF)
if(WANDREC_FUZZ AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(fuzz_wand_link fuzz_wand_link.cpp ${CMAKE_CURRENT_SOURCE_DIR}/../../drivers/serial/wand_link.cpp)
  # -Wshadow=local of the shared warning flags is gcc-only.
  target_compile_options(fuzz_wand_link PRIVATE -fsanitize=fuzzer,address,undefined -Wno-unknown-warning-option)
  target_link_options(fuzz_wand_link PRIVATE -fsanitize=fuzzer,address,undefined)
  add_test(NAME fuzz_wand_link_smoke COMMAND fuzz_wand_link -runs=20000 -max_len=512 -seed=1)
  set_tests_properties(fuzz_wand_link_smoke PROPERTIES LABELS unit TIMEOUT 120)
elseif(WANDREC_FUZZ)
  message(STATUS "WANDREC_FUZZ ignored: libFuzzer needs clang (compiler is ${CMAKE_CXX_COMPILER_ID})")
endif()
