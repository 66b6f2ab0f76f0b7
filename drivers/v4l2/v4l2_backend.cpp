// SPDX-License-Identifier: MIT
#include "drivers/v4l2/v4l2_backend.hpp"

#include "drivers/v4l2/v4l2_options.hpp"
#include "drivers/v4l2/v4l2_source.hpp"

namespace wandrec::drivers {

CameraBackend v4l2_backend() {
  return typed_backend<FrameSource, V4l2Options>(
      "v4l2", "camera.v4l2",
      [](TomlReader& r, const OptionContext&) { return v4l2_options_from_toml(r); },
      [](const V4l2Options& o, SourceContext&) -> std::unique_ptr<FrameSource> {
        return std::make_unique<V4l2FrameSource>(o);
      },
      [](const V4l2Options& o) {
        return o.device + " " + std::to_string(o.width) + "x" + std::to_string(o.height) + " @ " +
               std::to_string(o.fps) + " fps";
      });
}

}  // namespace wandrec::drivers
