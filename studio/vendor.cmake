# SPDX-License-Identifier: MIT
# wandrec_vendor_npm(NAME VERSION SHA256 FILES...): puts FILES of the npm
# package NAME@VERSION into ${WANDREC_STUDIO_WEB_DIR}/vendor/NAME/ at
# configure time. The tarball comes from `npm pack` once and is kept in
# ~/.cache/wandrec-npm (XDG_CACHE_HOME honoured), so later configures, new
# build trees and CI runs with that cache need no network. A tarball whose
# SHA-256 differs from the pinned one stops the configure step.
find_program(WANDREC_NPM_EXECUTABLE NAMES npm)
include(${PROJECT_SOURCE_DIR}/cmake/WandrecNpmCache.cmake)
function(wandrec_vendor_npm name version sha256)
  set(_dest ${WANDREC_STUDIO_WEB_DIR}/vendor/${name})
  set(_stamp ${_dest}/.vendored-${version})
  if(EXISTS ${_stamp})
    return()
  endif()
  wandrec_npm_pack(${name} ${version} ${sha256} "${WANDREC_NPM_EXECUTABLE}" _tgz)
  set(_tmp ${CMAKE_CURRENT_BINARY_DIR}/npm-${name})
  file(REMOVE_RECURSE ${_tmp} ${_dest})
  file(ARCHIVE_EXTRACT INPUT ${_tgz} DESTINATION ${_tmp})
  foreach(f ${ARGN})
    get_filename_component(_dir ${f} DIRECTORY)
    file(COPY ${_tmp}/package/${f} DESTINATION ${_dest}/${_dir})
  endforeach()
  file(REMOVE_RECURSE ${_tmp})
  file(WRITE ${_stamp} "${name}@${version} ${sha256}\n")
endfunction()
