// SPDX-License-Identifier: MIT
#pragma once
// The libcamera back end: camera.source = "libcamera", options in
// [camera.libcamera] (LibcameraOptions), a LibcameraFrameSource. Without
// WANDREC_WITH_LIBCAMERA the options still parse but there is no factory.
#include "drivers/backend.hpp"

namespace wandrec::drivers {

CameraBackend libcamera_backend();

}  // namespace wandrec::drivers
