# SPDX-License-Identifier: MIT
# Cross-compiling wandrec for a 64-bit Raspberry Pi class board running
# Debian 12 / Raspberry Pi OS (bookworm, arm64) on a Debian 12 x86_64 host.
#
# Needs Debian's cross toolchain and the :arm64 -dev packages installed
# multiarch next to the host's (scripts/cross-build-arm64 installs them):
# headers in /usr/include and /usr/include/aarch64-linux-gnu, libraries and
# .pc files in /usr/lib/aarch64-linux-gnu. Debian's aarch64-linux-gnu-gcc
# searches those multiarch directories by itself, so no sysroot is set.
#
#   cmake -S . -B build/arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/toolchain-arm64.cmake
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(WANDREC_CROSS_TRIPLE aarch64-linux-gnu)

set(CMAKE_C_COMPILER ${WANDREC_CROSS_TRIPLE}-gcc)
set(CMAKE_CXX_COMPILER ${WANDREC_CROSS_TRIPLE}-g++)

# Only the target's libraries and headers; programs (pkg-config, ninja) from the host.
set(CMAKE_LIBRARY_ARCHITECTURE ${WANDREC_CROSS_TRIPLE})
set(CMAKE_FIND_ROOT_PATH /usr/${WANDREC_CROSS_TRIPLE})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
# CMake packages (GTest, spdlog, fmt, ...) of the target architecture first.
list(PREPEND CMAKE_PREFIX_PATH /usr/lib/${WANDREC_CROSS_TRIPLE}/cmake)

# pkg-config must read the arm64 .pc files only, never the host's.
set(ENV{PKG_CONFIG_LIBDIR} /usr/lib/${WANDREC_CROSS_TRIPLE}/pkgconfig:/usr/share/pkgconfig)
set(ENV{PKG_CONFIG_PATH} "")

# -dev packages that cannot be installed next to the host's (Debian 12:
# libapriltag-dev ships an arch-specific file in /usr/share; the OpenCV
# calib3d/imgcodecs -dev chain pulls GDAL & co. that are not Multi-Arch:
# same, and apt would remove the host's OpenCV). scripts/cross-build-arm64
# unpacks those arm64 .debs into this directory instead of installing them.
if(NOT WANDREC_ARM64_EXTRA_ROOT)
  get_filename_component(WANDREC_ARM64_EXTRA_ROOT "${CMAKE_CURRENT_LIST_DIR}/../build/arm64-extra-root" ABSOLUTE)
endif()
if(EXISTS "${WANDREC_ARM64_EXTRA_ROOT}/usr/lib/${WANDREC_CROSS_TRIPLE}")
  list(APPEND CMAKE_FIND_ROOT_PATH ${WANDREC_ARM64_EXTRA_ROOT})
  set(_wandrec_extra_libs "")
  foreach(dir usr/lib/${WANDREC_CROSS_TRIPLE} usr/lib usr/lib/ogdi/4.1)
    string(APPEND _wandrec_extra_libs " -Wl,-rpath-link,${WANDREC_ARM64_EXTRA_ROOT}/${dir}")
  endforeach()
  set(CMAKE_EXE_LINKER_FLAGS_INIT "-L${WANDREC_ARM64_EXTRA_ROOT}/usr/lib/${WANDREC_CROSS_TRIPLE}${_wandrec_extra_libs}")
  set(CMAKE_SHARED_LINKER_FLAGS_INIT "${CMAKE_EXE_LINKER_FLAGS_INIT}")
  set(ENV{PKG_CONFIG_LIBDIR} "$ENV{PKG_CONFIG_LIBDIR}:${WANDREC_ARM64_EXTRA_ROOT}/usr/lib/${WANDREC_CROSS_TRIPLE}/pkgconfig")
endif()

# Test executables cannot run on the build host: list their tests when
# ctest runs (on the board, or here under qemu-user when qemu-user-static
# is installed), not right after linking.
set(CMAKE_GTEST_DISCOVER_TESTS_DISCOVERY_MODE PRE_TEST)
find_program(WANDREC_QEMU_AARCH64 qemu-aarch64-static)
if(WANDREC_QEMU_AARCH64)
  # The arm64 libraries are installed multiarch under /, so / is the prefix;
  # the unpacked ones are found through the guest's LD_LIBRARY_PATH.
  set(_wandrec_ld_path "")
  foreach(dir usr/lib/${WANDREC_CROSS_TRIPLE} usr/lib usr/lib/ogdi/4.1)
    list(APPEND _wandrec_ld_path "${WANDREC_ARM64_EXTRA_ROOT}/${dir}")
  endforeach()
  list(JOIN _wandrec_ld_path ":" _wandrec_ld_path)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${WANDREC_QEMU_AARCH64} -L / -E LD_LIBRARY_PATH=${_wandrec_ld_path})
endif()
