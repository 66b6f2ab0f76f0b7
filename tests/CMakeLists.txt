# Tests, one subfolder per module (tests/<module>/CMakeLists.txt), plus
# tests/integration (whole chain, replay sources) and tests/hil (emulated
# kernel devices under QEMU). Labels: unit, integration, hil. tests/support
# holds header-only helpers the suites share (programs.hpp: starting the
# project's programs, natively or under the cross build's emulator).
file(GLOB _wandrec_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _wandrec_test_dirs)
foreach(dir ${_wandrec_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
