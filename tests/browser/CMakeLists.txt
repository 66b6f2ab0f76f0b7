# SPDX-License-Identifier: MIT
# Browser test of the studio (label `browser`): Debian's chromium, headless,
# driven by npm puppeteer-core (pinned; installed once into the build tree
# by a CTest fixture, npm's cache ~/.npm keeps the download), against a
# running `wandrec studio`. The screenshot is left in
# <build>/tests/browser/artifacts/studio.png.
find_program(WANDREC_CHROMIUM_EXECUTABLE NAMES chromium chromium-browser)
find_program(WANDREC_NODE_EXECUTABLE NAMES node nodejs)
find_program(WANDREC_NPM_EXECUTABLE NAMES npm)

set(WANDREC_PUPPETEER_VERSION 26.1.0)
set(WANDREC_BROWSER_TOOLS ${PROJECT_BINARY_DIR}/node-tools/browser)
add_test(NAME browser_install_puppeteer
         COMMAND ${CMAKE_COMMAND} -DNPM=${WANDREC_NPM_EXECUTABLE} -DPREFIX=${WANDREC_BROWSER_TOOLS}
                 -DPACKAGE=puppeteer-core -DVERSION=${WANDREC_PUPPETEER_VERSION}
                 -P ${PROJECT_SOURCE_DIR}/tests/support/npm_install.cmake)
set_tests_properties(browser_install_puppeteer PROPERTIES
                     FIXTURES_SETUP puppeteer LABELS browser TIMEOUT 300)

if(NOT WANDREC_CHROMIUM_EXECUTABLE)
  set(WANDREC_CHROMIUM_EXECUTABLE "chromium-not-found:apt-get-install-chromium")
endif()
add_test(NAME browser_studio
         COMMAND ${CMAKE_COMMAND} -E env
                 WANDREC=$<TARGET_FILE:wandrec> CHROMIUM=${WANDREC_CHROMIUM_EXECUTABLE}
                 NODE_TOOLS=${WANDREC_BROWSER_TOOLS} ARTIFACTS=${CMAKE_CURRENT_BINARY_DIR}/artifacts
                 ${WANDREC_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/studio_test.mjs)
set_tests_properties(browser_studio PROPERTIES
                     FIXTURES_REQUIRED puppeteer LABELS browser TIMEOUT 1800)
