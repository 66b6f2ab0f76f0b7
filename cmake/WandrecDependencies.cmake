# SPDX-License-Identifier: MIT
# Finds every dependency. A missing one stops the configure step with the name
# of the Debian package to install (scripts/bootstrap installs them all).
find_package(PkgConfig)
if(NOT PKG_CONFIG_FOUND)
  message(FATAL_ERROR "pkg-config not found: apt-get install pkg-config (or run scripts/bootstrap)")
endif()

function(wandrec_missing what debian_pkg)
  message(FATAL_ERROR "${what} not found: apt-get install ${debian_pkg} (or run scripts/bootstrap)")
endfunction()

# CMake package, imported target, Debian package.
macro(wandrec_find_cmake pkg target debian_pkg)
  find_package(${pkg} QUIET ${ARGN})
  if(NOT TARGET ${target})
    wandrec_missing("${pkg} (${target})" ${debian_pkg})
  endif()
endmacro()

# pkg-config module -> imported target PkgConfig::<var>.
macro(wandrec_find_pkgconfig var module debian_pkg)
  pkg_check_modules(${var} QUIET IMPORTED_TARGET ${module})
  if(NOT ${var}_FOUND)
    wandrec_missing("${module} (pkg-config)" ${debian_pkg})
  endif()
endmacro()

wandrec_find_cmake(Eigen3 Eigen3::Eigen libeigen3-dev NO_MODULE)
wandrec_find_cmake(tomlplusplus tomlplusplus::tomlplusplus libtomlplusplus-dev)
wandrec_find_cmake(nlohmann_json nlohmann_json::nlohmann_json nlohmann-json3-dev)
wandrec_find_cmake(spdlog spdlog::spdlog libspdlog-dev)
wandrec_find_cmake(CLI11 CLI11::CLI11 libcli11-dev)
wandrec_find_cmake(OpenSSL OpenSSL::Crypto libssl-dev)
wandrec_find_cmake(Threads Threads::Threads libc6-dev)
wandrec_find_pkgconfig(APRILTAG apriltag libapriltag-dev)
wandrec_find_pkgconfig(SYSTEMD libsystemd libsystemd-dev)
wandrec_find_pkgconfig(LIBJPEG libjpeg libjpeg62-turbo-dev)
wandrec_find_pkgconfig(LIBPNG libpng libpng-dev)
wandrec_find_pkgconfig(MOSQUITTO libmosquitto libmosquitto-dev)
wandrec_find_pkgconfig(HTTPLIB cpp-httplib libcpp-httplib-dev)

# Standalone Asio is header-only and ships no CMake or pkg-config file.
find_path(ASIO_INCLUDE_DIR asio.hpp)
if(NOT ASIO_INCLUDE_DIR)
  wandrec_missing("standalone Asio (asio.hpp)" libasio-dev)
endif()
add_library(wandrec_asio INTERFACE)
target_include_directories(wandrec_asio SYSTEM INTERFACE ${ASIO_INCLUDE_DIR})
target_compile_definitions(wandrec_asio INTERFACE ASIO_STANDALONE ASIO_NO_DEPRECATED)
target_link_libraries(wandrec_asio INTERFACE Threads::Threads)

find_path(V4L2_INCLUDE_DIR linux/videodev2.h)
if(NOT V4L2_INCLUDE_DIR)
  wandrec_missing("V4L2 headers (linux/videodev2.h)" linux-libc-dev)
endif()

# Debian's split OpenCV -dev packages ship no CMake/pkg-config files (see docs/dependencies.md).
find_package(OpenCVSplit REQUIRED)

if(WANDREC_WITH_LIBCAMERA)
  wandrec_find_pkgconfig(LIBCAMERA libcamera libcamera-dev)
endif()
if(WANDREC_WITH_GPIOD)
  wandrec_find_pkgconfig(GPIODCXX libgpiodcxx libgpiod-dev)
endif()
if(WANDREC_WITH_SERIALPORT)
  wandrec_find_pkgconfig(SERIALPORT libserialport libserialport-dev)
endif()
