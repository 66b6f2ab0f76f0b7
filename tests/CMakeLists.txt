# SPDX-License-Identifier: MIT
# Tests, one subfolder per module (tests/<module>/CMakeLists.txt), plus
# tests/integration (whole chain, replay sources) and tests/hil (emulated
# kernel devices under QEMU) and tests/browser (the studio in headless
# chromium). Labels: unit, integration, hil, browser. tests/support holds
# header-only helpers the suites share (programs.hpp: starting the project's
# programs, natively or under the cross build's emulator) and
# npm_install.cmake (the fixture that installs a pinned npm package).
file(GLOB _wandrec_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _wandrec_test_dirs)
foreach(dir ${_wandrec_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
