# CTest fixture: installs the Khronos glTF validator (npm) into the build
# tree unless it is already there. cmake -DNPM=<npm> -DPREFIX=<dir> -DVERSION=<v> -P this
if(EXISTS "${PREFIX}/node_modules/gltf-validator/package.json")
  file(READ "${PREFIX}/node_modules/gltf-validator/package.json" _pkg)
  string(JSON _have GET "${_pkg}" version)
  if(_have STREQUAL VERSION)
    message(STATUS "gltf-validator ${_have} already in ${PREFIX}")
    return()
  endif()
endif()
if(NOT NPM)
  message(FATAL_ERROR "npm not found: install Node.js and npm (scripts/bootstrap does)")
endif()
file(MAKE_DIRECTORY "${PREFIX}")
execute_process(COMMAND "${NPM}" install --prefix "${PREFIX}" --no-audit --no-fund --no-save
                        "gltf-validator@${VERSION}"
                RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0)
  message(FATAL_ERROR "npm install gltf-validator@${VERSION} failed (${_rc})")
endif()
