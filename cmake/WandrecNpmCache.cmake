# SPDX-License-Identifier: MIT
# The cache of npm tarballs shared by build trees and CI runs:
# ~/.cache/wandrec-npm (XDG_CACHE_HOME honoured). Usable from a project and
# from `cmake -P` scripts.
#
# wandrec_npm_cache_dir(VAR): the cache directory.
# wandrec_npm_pack(NAME VERSION SHA256 NPM VAR): the path of NAME@VERSION's
#   tarball in the cache, fetched with `npm pack` the first time. A tarball
#   whose SHA-256 differs from the pinned one is an error.
function(wandrec_npm_cache_dir var)
  if(DEFINED ENV{XDG_CACHE_HOME})
    set(${var} $ENV{XDG_CACHE_HOME}/wandrec-npm PARENT_SCOPE)
  else()
    set(${var} $ENV{HOME}/.cache/wandrec-npm PARENT_SCOPE)
  endif()
endfunction()

function(wandrec_npm_pack name version sha256 npm var)
  wandrec_npm_cache_dir(_cache)
  # npm pack names @scope/pkg's tarball scope-pkg-VERSION.tgz
  string(REGEX REPLACE "^@" "" _file ${name})
  string(REPLACE "/" "-" _file ${_file})
  set(_tgz ${_cache}/${_file}-${version}.tgz)
  if(NOT EXISTS ${_tgz})
    if(NOT npm)
      message(FATAL_ERROR "npm not found (needed once to fetch ${name}@${version}): "
                          "apt-get install npm, or put ${_file}-${version}.tgz into ${_cache}")
    endif()
    file(MAKE_DIRECTORY ${_cache})
    message(STATUS "npm pack ${name}@${version} into ${_cache}")
    execute_process(COMMAND ${npm} pack ${name}@${version} --silent
                    WORKING_DIRECTORY ${_cache} RESULT_VARIABLE _rc OUTPUT_QUIET)
    if(NOT _rc EQUAL 0 OR NOT EXISTS ${_tgz})
      message(FATAL_ERROR "npm pack ${name}@${version} failed (${_rc})")
    endif()
  endif()
  file(SHA256 ${_tgz} _have)
  if(NOT _have STREQUAL sha256)
    message(FATAL_ERROR "${_tgz}: SHA-256 ${_have}, expected ${sha256}; remove it to fetch again")
  endif()
  set(${var} ${_tgz} PARENT_SCOPE)
endfunction()
