# SPDX-License-Identifier: MIT
# wandrec_vendor_npm(NAME VERSION SHA256 FILES...): puts FILES of the npm
# package NAME@VERSION into ${WANDREC_STUDIO_WEB_DIR}/vendor/NAME/ at
# configure time. The tarball comes from `npm pack` once and is kept in
# ~/.cache/wandrec-npm (XDG_CACHE_HOME honoured), so later configures, new
# build trees and CI runs with that cache need no network. A tarball whose
# SHA-256 differs from the pinned one stops the configure step.
find_program(WANDREC_NPM_EXECUTABLE NAMES npm)
function(wandrec_vendor_npm name version sha256)
  if(DEFINED ENV{XDG_CACHE_HOME})
    set(_cache $ENV{XDG_CACHE_HOME}/wandrec-npm)
  else()
    set(_cache $ENV{HOME}/.cache/wandrec-npm)
  endif()
  set(_tgz ${_cache}/${name}-${version}.tgz)
  set(_dest ${WANDREC_STUDIO_WEB_DIR}/vendor/${name})
  set(_stamp ${_dest}/.vendored-${version})
  if(EXISTS ${_stamp})
    return()
  endif()
  if(NOT EXISTS ${_tgz})
    if(NOT WANDREC_NPM_EXECUTABLE)
      message(FATAL_ERROR "npm not found (needed once to fetch ${name}@${version}): "
                          "apt-get install npm, or put ${name}-${version}.tgz into ${_cache}")
    endif()
    file(MAKE_DIRECTORY ${_cache})
    message(STATUS "studio: npm pack ${name}@${version} into ${_cache}")
    execute_process(COMMAND ${WANDREC_NPM_EXECUTABLE} pack ${name}@${version} --silent
                    WORKING_DIRECTORY ${_cache} RESULT_VARIABLE _rc OUTPUT_QUIET)
    if(NOT _rc EQUAL 0 OR NOT EXISTS ${_tgz})
      message(FATAL_ERROR "npm pack ${name}@${version} failed (${_rc})")
    endif()
  endif()
  file(SHA256 ${_tgz} _have)
  if(NOT _have STREQUAL sha256)
    message(FATAL_ERROR "${_tgz}: SHA-256 ${_have}, expected ${sha256}; remove it to fetch again")
  endif()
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
