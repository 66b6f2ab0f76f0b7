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

# Optional driver libraries: a probe built without one reports its checks as
# skipped with the reason instead of not existing.
function(wandrec_hil_optional out)
  set(libs "")
  set(defs "")
  foreach(lib ${ARGN})
    if(TARGET ${lib})
      list(APPEND libs ${lib})
      string(TOUPPER ${lib} up)
      list(APPEND defs HIL_HAVE_${up}=1)
    endif()
  endforeach()
  set(${out}_LIBS ${libs} PARENT_SCOPE)
  set(${out}_DEFS ${defs} PARENT_SCOPE)
endfunction()

wandrec_hil_optional(SERIAL wandrec_serial)
wandrec_hil_group(NAME serial PROBE hil_serial_probe SOURCES hil_serial_probe.cpp hil_util.cpp
                  LIBS ${SERIAL_LIBS} nlohmann_json::nlohmann_json DEFINITIONS ${SERIAL_DEFS})

wandrec_hil_optional(V4L2 wandrec_v4l2 wandrec_tracker)
if(TARGET wandrec AND TARGET wandrec_tracker)  # the cube frames come from `wandrec render`
  list(APPEND V4L2_DEFS WANDREC_HIL_WANDREC_CLI="$<TARGET_FILE:wandrec>")
  list(APPEND V4L2_LIBS OpenCV::imgcodecs)
else()
  list(REMOVE_ITEM V4L2_DEFS HIL_HAVE_WANDREC_TRACKER=1)
endif()
wandrec_hil_group(NAME vivid PROBE hil_v4l2_probe
                  SOURCES hil_v4l2_probe.cpp vivid_output.cpp hil_util.cpp
                  LIBS ${V4L2_LIBS} DEFINITIONS ${V4L2_DEFS} WANDREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET wandrec)
  add_dependencies(hil_v4l2_probe wandrec)
endif()

wandrec_hil_optional(GPIO wandrec_gpio)
if(TARGET wandrecd)
  list(APPEND GPIO_DEFS WANDREC_HIL_WANDRECD="$<TARGET_FILE:wandrecd>")
  list(APPEND GPIO_LIBS wandrec_daemon)  # control_request: is wandrecd ready?
endif()
wandrec_hil_group(NAME gpio PROBE hil_gpio_probe SOURCES hil_gpio_probe.cpp hil_util.cpp
                  LIBS ${GPIO_LIBS} nlohmann_json::nlohmann_json DEFINITIONS ${GPIO_DEFS}
                  WANDREC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(TARGET wandrecd)
  add_dependencies(hil_gpio_probe wandrecd)
endif()

wandrec_hil_optional(LIBCAMERA wandrec_libcamera)
wandrec_hil_group(NAME libcamera PROBE hil_libcamera_probe SOURCES hil_libcamera_probe.cpp hil_util.cpp
                  LIBS ${LIBCAMERA_LIBS} DEFINITIONS ${LIBCAMERA_DEFS})
