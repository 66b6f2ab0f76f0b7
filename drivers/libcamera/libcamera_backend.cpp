// SPDX-License-Identifier: MIT
#include "drivers/libcamera/libcamera_backend.hpp"

#include "drivers/frame.hpp"
#include "drivers/libcamera/libcamera_options.hpp"
#ifdef WANDREC_HAVE_LIBCAMERA
#include "drivers/libcamera/libcamera_source.hpp"
#endif

namespace wandrec::drivers {

CameraBackend libcamera_backend() {
  std::function<std::unique_ptr<FrameSource>(const LibcameraOptions&, SourceContext&)> make;
#ifdef WANDREC_HAVE_LIBCAMERA
  make = [](const LibcameraOptions& o, SourceContext&) -> std::unique_ptr<FrameSource> {
    return std::make_unique<LibcameraFrameSource>(o);
  };
#endif
  return typed_backend<FrameSource, LibcameraOptions>(
      "libcamera", "camera.libcamera",
      [](TomlReader& r, const OptionContext&) { return libcamera_options_from_toml(r); }, make,
      [](const LibcameraOptions& o) {
        return (o.camera_id.empty() ? "#" + std::to_string(o.index) : o.camera_id) + " " +
               std::to_string(o.width) + "x" + std::to_string(o.height);
      });
}

}  // namespace wandrec::drivers
