# SPDX-License-Identifier: MIT
# CTest fixture: npm-installs PACKAGE@VERSION into PREFIX unless that exact
# version is already there. cmake -DNPM=<npm> -DPREFIX=<dir> -DPACKAGE=<name> -DVERSION=<v> -P this
set(_pkg_json "${PREFIX}/node_modules/${PACKAGE}/package.json")
if(EXISTS "${_pkg_json}")
  file(READ "${_pkg_json}" _pkg)
  string(JSON _have GET "${_pkg}" version)
  if(_have STREQUAL VERSION)
    message(STATUS "${PACKAGE} ${_have} already in ${PREFIX}")
    return()
  endif()
endif()
if(NOT NPM)
  message(FATAL_ERROR "npm not found: install Node.js and npm (scripts/bootstrap does)")
endif()
file(MAKE_DIRECTORY "${PREFIX}")
execute_process(COMMAND "${NPM}" install --prefix "${PREFIX}" --no-audit --no-fund --no-save
                        --prefer-offline "${PACKAGE}@${VERSION}"
                RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "npm install ${PACKAGE}@${VERSION} failed (${_rc})")
endif()
