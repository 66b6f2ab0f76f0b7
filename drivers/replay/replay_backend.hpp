// SPDX-License-Identifier: MIT
#pragma once
// The replay back ends: camera.source = "replay" ([camera.replay]: dir,
// pace) and buttons.source = "replay" ([buttons.replay]: file). Both share
// the SourceContext's ReplayClock; at pace "fast" the camera asks for a
// lossless tracker stage so poses and events keep file order.
#include <filesystem>

#include "drivers/backend.hpp"
#include "drivers/replay/replay_clock.hpp"

namespace wandrec::drivers {

struct ReplayCameraOptions {
  std::filesystem::path dir;  // frames.csv and its images
  ReplayPace pace = ReplayPace::Realtime;
};

struct ReplayButtonOptions {
  std::filesystem::path file;  // events.csv
};

CameraBackend replay_camera_backend();
ButtonBackend replay_button_backend();

}  // namespace wandrec::drivers
