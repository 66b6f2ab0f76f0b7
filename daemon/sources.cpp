#include "daemon/sources.hpp"

#include <stdexcept>

#include "drivers/replay/replay_event_source.hpp"
#include "drivers/replay/replay_frame_source.hpp"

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
  } else {
    throw std::runtime_error("camera.source \"" + c.camera_source + "\" is not built in");
  }
  if (c.buttons_source == "replay") {
    s.events = std::make_unique<drivers::ReplayEventSource>(c.events_file, s.clock);
  } else {
    throw std::runtime_error("buttons.source \"" + c.buttons_source + "\" is not built in");
  }
  return s;
}

}  // namespace wandrec::daemon
