// SPDX-License-Identifier: MIT
#pragma once
// Every difference between libcamera versions that wandrec meets, in one
// place. Built and tested against Debian 12's libcamera 0.0.3; Raspberry Pi
// OS ships a newer fork (0.1+), whose differences are noted here:
//
// - generateConfiguration() takes std::vector<StreamRole> in 0.0.3 and a
//   Span<const StreamRole> from 0.1; a braced list compiles with both.
// - ControlList::get() returns std::optional<T> since 0.0.1 (0.0.3 has it).
// - CameraConfiguration::orientation (0.2+) replaces ::transform; wandrec
//   sets neither (the tracker works on the sensor's image as it comes).
// - Only one CameraManager may exist per process (all versions): it is
//   shared through shared_camera_manager().
#include <libcamera/camera.h>
#include <libcamera/camera_manager.h>
#include <libcamera/version.h>

#include <memory>

namespace wandrec::drivers::libcamera_compat {

inline constexpr int kVersionMajor = LIBCAMERA_VERSION_MAJOR;
inline constexpr int kVersionMinor = LIBCAMERA_VERSION_MINOR;
inline constexpr int kVersionPatch = LIBCAMERA_VERSION_PATCH;

inline std::unique_ptr<libcamera::CameraConfiguration> generate_configuration(
    libcamera::Camera& camera, libcamera::StreamRole role) {
  return camera.generateConfiguration({role});
}

// The process-wide started CameraManager; stopped when the last user lets go.
// Throws std::runtime_error when it cannot start.
std::shared_ptr<libcamera::CameraManager> shared_camera_manager();

}  // namespace wandrec::drivers::libcamera_compat
