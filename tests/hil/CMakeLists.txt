# SPDX-License-Identifier: MIT
# Hardware-in-the-loop tests (label `hil`): the driver libraries against real
# kernel drivers (vivid, gpio-sim, a 16550 UART, vimc + libcamera) inside a
# QEMU guest that boots Debian's kernel; docs/hil.md explains the harness.
#
#   hil.prepare                fetch + cache the guest (guest/setup); fixture
#   hil.<group>.boot           one guest boot running the group's probe
#   hil.<group>.<Suite>.<Test> one check each, verdict read from that run
#
# A probe is a GoogleTest program that runs INSIDE the guest; CTest never
# runs it on the host except to list its tests (see ./result).
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux" OR CMAKE_CROSSCOMPILING)
  return()
endif()

set(HIL_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(HIL_RESULTS ${CMAKE_CURRENT_BINARY_DIR}/results)

# On the host, no guest: whether a group without its out-of-tree kernel
# modules skips (by hand) or fails (CI=true), see ./module-check.
add_test(NAME hil_module_check COMMAND ${HIL_DIR}/test-module-check)
set_tests_properties(hil_module_check PROPERTIES LABELS unit TIMEOUT 30)

add_test(NAME hil.prepare COMMAND ${HIL_DIR}/guest/setup)
set_tests_properties(hil.prepare PROPERTIES LABELS hil FIXTURES_SETUP hil_guest TIMEOUT 540
                                            RESOURCE_LOCK wandrec_hil)

# wandrec_hil_group(NAME group PROBE target SOURCES ... LIBS ... [DEFINITIONS ...])
function(wandrec_hil_group)
  cmake_parse_arguments(G "" "NAME;PROBE" "SOURCES;LIBS;DEFINITIONS" ${ARGN})
  add_executable(${G_PROBE} ${G_SOURCES})
  target_link_libraries(${G_PROBE} PRIVATE ${G_LIBS} GTest::gtest_main)
  target_compile_definitions(${G_PROBE} PRIVATE ${G_DEFINITIONS})
  set(res ${HIL_RESULTS}/${G_NAME})
  add_test(NAME hil.${G_NAME}.boot
           COMMAND ${HIL_DIR}/run-group ${G_NAME} $<TARGET_FILE:${G_PROBE}> ${res})
  set_tests_properties(hil.${G_NAME}.boot PROPERTIES
    LABELS hil FIXTURES_REQUIRED hil_guest FIXTURES_SETUP hil_${G_NAME}
    SKIP_RETURN_CODE 77 TIMEOUT 300 RESOURCE_LOCK wandrec_hil)
  set_target_properties(${G_PROBE} PROPERTIES CROSSCOMPILING_EMULATOR "${HIL_DIR}/result;${res}")
  gtest_discover_tests(${G_PROBE} TEST_PREFIX "hil.${G_NAME}." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS hil FIXTURES_REQUIRED hil_${G_NAME} SKIP_RETURN_CODE 77 TIMEOUT 30)
endfunction()

# A driver library whose hardware API is optional (WANDREC_WITH_*): a probe
# built without it reports its checks as skipped with the reason instead of
# not existing. HIL_HAVE_<LIB> tells the probe the hardware part is built.
function(wandrec_hil_optional out lib option)
  if(${option})
    set(${out}_DEFS HIL_HAVE_${lib}=1 PARENT_SCOPE)
  else()
    set(${out}_DEFS "" PARENT_SCOPE)
  endif()
endfunction()

wandrec_hil_optional(SERIAL SERIALPORT WANDREC_WITH_SERIALPORT)
wandrec_hil_group(NAME serial PROBE hil_serial_probe SOURCES hil_serial_probe.cpp hil_util.cpp
                  LIBS wandrec_serial nlohmann_json::nlohmann_json DEFINITIONS ${SERIAL_DEFS})

# The cube frames come from `wandrec render`.
wandrec_hil_group(NAME vivid PROBE hil_v4l2_probe
                  SOURCES hil_v4l2_probe.cpp vivid_output.cpp hil_util.cpp
                  LIBS wandrec_v4l2 wandrec_tracker OpenCV::imgcodecs
                  DEFINITIONS WANDREC_HIL_WANDREC_CLI="$<TARGET_FILE:wandrec>"
                              WANDREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(hil_v4l2_probe wandrec)

wandrec_hil_optional(GPIO GPIOD WANDREC_WITH_GPIOD)
# wandrec_daemon for control_request: is wandrecd ready?
wandrec_hil_group(NAME gpio PROBE hil_gpio_probe SOURCES hil_gpio_probe.cpp hil_util.cpp
                  LIBS wandrec_gpio wandrec_daemon nlohmann_json::nlohmann_json
                  DEFINITIONS ${GPIO_DEFS} WANDREC_HIL_WANDRECD="$<TARGET_FILE:wandrecd>"
                  WANDREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(hil_gpio_probe wandrecd)

wandrec_hil_optional(LIBCAMERA LIBCAMERA WANDREC_WITH_LIBCAMERA)
wandrec_hil_group(NAME libcamera PROBE hil_libcamera_probe SOURCES hil_libcamera_probe.cpp hil_util.cpp
                  LIBS wandrec_libcamera DEFINITIONS ${LIBCAMERA_DEFS})
