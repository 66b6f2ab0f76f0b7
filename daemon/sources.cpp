// SPDX-License-Identifier: MIT
#include "daemon/sources.hpp"

#include "drivers/registry.hpp"

namespace wandrec::daemon {

Sources make_sources(const DaemonConfig& c) {
  drivers::SourceContext ctx;
  Sources s;
  s.frames = drivers::make_camera(c.camera_source, ctx);
  s.events = drivers::make_buttons(c.buttons_source, ctx);
  s.clock = ctx.clock;
  s.lossless = ctx.lossless;
  return s;
}

}  // namespace wandrec::daemon
