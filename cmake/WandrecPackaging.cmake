# SPDX-License-Identifier: MIT
# Installation layout, man pages and the Debian package (CPack DEB); see
# docs/packaging.md. Included by the top-level CMakeLists.txt after every
# module, so the programs' targets exist.
#
#   cmake --install build/x --prefix /usr --destdir /tmp/root   # the tree
#   scripts/package                                             # the .debs
#
# The layout is a Debian system's: programs in /usr/bin (the unit runs
# /usr/bin/wandrecd), the unit, sysusers.d and tmpfiles.d entries under
# /usr/lib, the configuration in /etc/wandrec, the example cube and camera
# files in /usr/share/wandrec, which the installed configuration names.
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "Install prefix (the unit runs /usr/bin/wandrecd)" FORCE)
endif()
include(GNUInstallDirs)
set(WANDREC_DATA_DIR ${CMAKE_INSTALL_DATADIR}/wandrec)
set(WANDREC_CONFIG_DIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/wandrec)
set(_pkg ${PROJECT_BINARY_DIR}/packaging)
set(_src ${PROJECT_SOURCE_DIR})

# ---- programs ----------------------------------------------------------------
install(TARGETS wandrec wandrecd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# ---- systemd -----------------------------------------------------------------
install(FILES ${_src}/systemd/wandrecd.service DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
install(FILES ${_src}/systemd/sysusers.d/wandrec.conf DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/sysusers.d)
install(FILES ${_src}/systemd/tmpfiles.d/wandrec.conf DESTINATION ${CMAKE_INSTALL_PREFIX}/lib/tmpfiles.d)

# ---- configuration -------------------------------------------------------------
# config/wandrec.toml names the cube and camera files relative to itself;
# the installed copy names the shipped examples by their full path, since
# only wandrec.toml lives in /etc/wandrec.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_src}/config/wandrec.toml)
file(READ ${_src}/config/wandrec.toml _config)
foreach(example cube-50mm.toml camera-640x480.toml)
  string(FIND "${_config}" "\"${example}\"" _at)
  if(_at EQUAL -1)
    message(FATAL_ERROR "config/wandrec.toml no longer names \"${example}\": update cmake/WandrecPackaging.cmake")
  endif()
  string(REPLACE "\"${example}\"" "\"${CMAKE_INSTALL_FULL_DATADIR}/wandrec/${example}\"" _config "${_config}")
endforeach()
file(CONFIGURE OUTPUT ${_pkg}/wandrec.toml CONTENT "${_config}" @ONLY)
install(FILES ${_pkg}/wandrec.toml DESTINATION ${WANDREC_CONFIG_DIR})
install(FILES ${_src}/config/cube-50mm.toml ${_src}/config/camera-640x480.toml DESTINATION ${WANDREC_DATA_DIR})

# ---- documentation -------------------------------------------------------------
# The unit's Documentation= names daemon.md and config.md here.
install(FILES ${_src}/README.md ${_src}/docs/daemon.md ${_src}/docs/config.md ${_src}/docs/config-drivers.md
              ${_src}/docs/systemd.md ${_src}/docs/packaging.md ${_src}/docs/formats.md
              ${_src}/docs/emitters.md ${_src}/docs/wandrec-motion.schema.json ${_pkg}/copyright
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${_src}/docs/images/axes.svg DESTINATION ${CMAKE_INSTALL_DOCDIR}/images)
# copyright in Debian's machine-readable format, from LICENSE (MIT, which
# Debian calls Expat): its "Copyright (c)" line, then the licence text
# indented, blank lines as " ."
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_src}/LICENSE)
file(READ ${_src}/LICENSE _license)
string(REGEX MATCH "Copyright \\(c\\) ([^\n]*)" _line "${_license}")
set(WANDREC_COPYRIGHT "${CMAKE_MATCH_1}")
string(FIND "${_license}" "Permission is hereby granted" _at)
if(WANDREC_COPYRIGHT STREQUAL "" OR _at EQUAL -1)
  message(FATAL_ERROR "LICENSE is no longer the MIT text: update cmake/WandrecPackaging.cmake")
endif()
string(SUBSTRING "${_license}" ${_at} -1 _license)
string(STRIP "${_license}" _license)
string(REGEX REPLACE "\n[ \t]*\n" "\n.\n" _license "${_license}")
string(REPLACE "\n" "\n " WANDREC_LICENSE_TEXT " ${_license}")
configure_file(${_src}/packaging/debian/copyright.in ${_pkg}/copyright @ONLY)

set(WANDREC_PACKAGE_MAINTAINER "wandrec developers <wandrec@example.org>"
    CACHE STRING "Maintainer field of the Debian package")
set(CPACK_PACKAGE_CONTACT "${WANDREC_PACKAGE_MAINTAINER}")
set(WANDREC_DEB_VERSION ${PROJECT_VERSION})
# the date of the sources' last commit (SOURCE_DATE_EPOCH if set): the same
# sources make the same package
if(DEFINED ENV{SOURCE_DATE_EPOCH})
  set(_epoch $ENV{SOURCE_DATE_EPOCH})
else()
  execute_process(COMMAND git -C ${_src} log -1 --format=%ct OUTPUT_VARIABLE _epoch
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE _git)
  if(NOT _git EQUAL 0 OR _epoch STREQUAL "")
    set(_epoch 0)
  endif()
endif()
set(_saved_epoch "$ENV{SOURCE_DATE_EPOCH}")
set(ENV{SOURCE_DATE_EPOCH} ${_epoch})
string(TIMESTAMP WANDREC_DEB_DATE "%a, %d %b %Y %H:%M:%S +0000" UTC)
set(ENV{SOURCE_DATE_EPOCH} "${_saved_epoch}")
configure_file(${_src}/packaging/debian/changelog.in ${_pkg}/changelog @ONLY)
add_custom_command(OUTPUT ${_pkg}/changelog.gz
                   COMMAND gzip -9nc ${_pkg}/changelog > ${_pkg}/changelog.gz
                   DEPENDS ${_pkg}/changelog VERBATIM)
add_custom_target(wandrec_changelog ALL DEPENDS ${_pkg}/changelog.gz)
install(FILES ${_pkg}/changelog.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})

# ---- man pages -------------------------------------------------------------------
# Generated from each program's --help and --version by help2man, with the
# sections in packaging/man/<program>.h2m. A cross build runs the programs
# under its emulator (qemu-user) through a small wrapper named like them.
find_program(WANDREC_HELP2MAN help2man)
if(NOT WANDREC_HELP2MAN)
  message(STATUS "help2man not found: no man pages (apt-get install help2man, or scripts/bootstrap)")
else()
  set(_man_targets "")
  foreach(entry "wandrec;1;record, process and publish wand motion as MR animation scripts"
                "wandrecd;8;wand recorder daemon: records takes and pushes MR animation scripts")
    list(GET entry 0 program)
    list(GET entry 1 section)
    list(GET entry 2 summary)
    set(run $<TARGET_FILE:${program}>)
    if(CMAKE_CROSSCOMPILING)
      if(NOT CMAKE_CROSSCOMPILING_EMULATOR)
        message(STATUS "no emulator for the cross build: no man page for ${program}")
        continue()
      endif()
      list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " _emulator)
      set(run ${_pkg}/run/${program})
      file(GENERATE OUTPUT ${run} CONTENT "#!/bin/sh\nexec ${_emulator} $<TARGET_FILE:${program}> \"$@\"\n"
           FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
    endif()
    set(page ${_pkg}/man/${program}.${section})
    add_custom_command(OUTPUT ${page}.gz
      COMMAND ${CMAKE_COMMAND} -E make_directory ${_pkg}/man
      COMMAND ${CMAKE_COMMAND} -E env SOURCE_DATE_EPOCH=${_epoch}
              ${WANDREC_HELP2MAN} --no-info --section=${section} --name=${summary}
              --include=${_src}/packaging/man/${program}.h2m --output=${page} ${run}
      COMMAND gzip -9nf ${page}
      DEPENDS ${program} ${_src}/packaging/man/${program}.h2m
      COMMENT "help2man: ${program}(${section})" VERBATIM)
    install(FILES ${page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
    list(APPEND _man_targets ${page}.gz)
  endforeach()
  add_custom_target(wandrec_man_pages ALL DEPENDS ${_man_targets})
endif()

# ---- the Debian package --------------------------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME wandrec)
set(CPACK_PACKAGE_VERSION ${WANDREC_DEB_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "recorder daemon for a handheld AprilTag-cube wand")
# the first line of Description is the summary above; this is the rest
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "wandrecd tracks the 6-DoF pose of a handheld cube with an AprilTag on each
face through a camera (V4L2, libcamera or a replayed file), records takes on
GPIO buttons or a serial wand link, cleans the path, reduces it to keyframes
and pushes the animation script to an MR server. The wandrec command line
tool controls the daemon and processes, renders and receives takes.")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/packages)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
# Library dependencies come from dpkg-shlibdeps; systemd runs sysusers and
# tmpfiles in the postinst and is what the unit is for.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS systemd)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${_src}/packaging/debian/conffiles ${_src}/packaging/debian/postinst
                                       ${_src}/packaging/debian/prerm ${_src}/packaging/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
if(CMAKE_CROSSCOMPILING)
  if(CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
    set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
  endif()
  # Libraries the cross build could not install but unpacked (see
  # cmake/toolchain-arm64.cmake): scripts/package unpacks their packages
  # with their control files, so dpkg-shlibdeps learns their dependencies.
  if(WANDREC_SHLIBDEPS_ROOTS)
    foreach(root ${WANDREC_SHLIBDEPS_ROOTS})
      list(APPEND CPACK_DEBIAN_PACKAGE_SHLIBDEPS_PRIVATE_DIRS ${root}/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}
                                                            ${root}/usr/lib)
    endforeach()
  endif()
endif()
include(CPack)
