// SPDX-License-Identifier: MIT
#pragma once
// The V4L2 back end: camera.source = "v4l2", options in [camera.v4l2]
// (V4l2Options), a V4l2FrameSource.
#include "drivers/backend.hpp"

namespace wandrec::drivers {

CameraBackend v4l2_backend();

}  // namespace wandrec::drivers
