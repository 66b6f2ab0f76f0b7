# SPDX-License-Identifier: MIT
# Tests, one subfolder per module (tests/<module>/CMakeLists.txt), plus
# tests/integration (whole chain, replay sources) and tests/hil (emulated
# kernel devices under QEMU) and tests/browser (the studio in headless
# chromium). Labels: unit, integration, hil, browser. tests/support holds
# header-only helpers the suites share (programs.hpp: starting the project's
# programs, natively or under the cross build's emulator) and
# npm_install.cmake (the fixture that installs a pinned npm package);
# tests/package is run by scripts/package, not by CTest.
add_subdirectory(browser)
add_subdirectory(common)
add_subdirectory(daemon)
add_subdirectory(drivers)
add_subdirectory(emit)
add_subdirectory(foundation)
add_subdirectory(fuzz)
add_subdirectory(hil)
add_subdirectory(integration)
add_subdirectory(net)
add_subdirectory(pipeline)
add_subdirectory(studio)
add_subdirectory(tracker)
