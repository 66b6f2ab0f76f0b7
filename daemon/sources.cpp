#include "daemon/sources.hpp"

#include <stdexcept>

#include "drivers/replay/replay_event_source.hpp"
#include "drivers/replay/replay_frame_source.hpp"
#include "drivers/serial/wand_link_source.hpp"
#include "drivers/v4l2/v4l2_source.hpp"
#ifdef WANDREC_HAVE_LIBCAMERA
#include "drivers/libcamera/libcamera_source.hpp"
#endif
#ifdef WANDREC_HAVE_GPIOD
#include "drivers/gpio/gpio_buttons.hpp"
#endif
#ifdef WANDREC_HAVE_SERIALPORT
#include "drivers/serial/serial_port.hpp"
#endif

namespace wandrec::daemon {

Sources make_sources(const DaemonConfig& c) {
  Sources s;
  const bool fast = c.camera_source == "replay" && c.replay_pace == drivers::ReplayPace::Fast;
  s.clock = std::make_shared<drivers::ReplayClock>(fast ? drivers::ReplayPace::Fast
                                                        : drivers::ReplayPace::Realtime);
  if (c.camera_source == "replay") {
    s.frames = std::make_unique<drivers::ReplayFrameSource>(
        drivers::ReplayFrameOptions{c.replay_dir}, s.clock);
    s.lossless = fast;
  } else if (c.camera_source == "v4l2") {
    s.frames = std::make_unique<drivers::V4l2FrameSource>(c.v4l2);
#ifdef WANDREC_HAVE_LIBCAMERA
  } else if (c.camera_source == "libcamera") {
    s.frames = std::make_unique<drivers::LibcameraFrameSource>(c.libcamera);
#endif
  } else {
    throw std::runtime_error("camera.source \"" + c.camera_source + "\" is not built in");
  }
  if (c.buttons_source == "replay") {
    s.events = std::make_unique<drivers::ReplayEventSource>(c.events_file, s.clock);
#ifdef WANDREC_HAVE_GPIOD
  } else if (c.buttons_source == "gpio") {
    s.events = std::make_unique<drivers::GpioEventSource>(c.gpio_buttons);
#endif
  } else if (c.buttons_source == "serial") {
#ifdef WANDREC_HAVE_SERIALPORT
    s.events = drivers::make_serial_event_source(c.serial);
#else
    s.events = drivers::make_fd_wand_link_source(c.serial);
#endif
  } else {
    throw std::runtime_error("buttons.source \"" + c.buttons_source + "\" is not built in");
  }
  return s;
}

}  // namespace wandrec::daemon
