// SPDX-License-Identifier: MIT
#pragma once
// The back ends of this build (drivers/backend.hpp), in the order the docs
// list them. Config reading looks up `source` keys and option tables here;
// the daemon builds its sources and status LED through it.
//
//   camera.source   replay | v4l2 | libcamera
//   buttons.source  replay | gpio | serial
//   [led]           gpio
#include <memory>
#include <string>
#include <vector>

#include "drivers/backend.hpp"
#include "drivers/event_source.hpp"
#include "drivers/frame.hpp"
#include "drivers/status_led.hpp"

namespace wandrec::drivers {

struct Registry {
  std::vector<CameraBackend> cameras;
  std::vector<ButtonBackend> buttons;
  std::vector<StatusLedBackend> status_leds;
};

const Registry& registry();

// The sources of a chosen back end; throws std::runtime_error naming the
// back end when it is unknown or not built in, else the back end's own error.
std::unique_ptr<FrameSource> make_camera(const BackendChoice& choice, SourceContext& ctx);
std::unique_ptr<EventSource> make_buttons(const BackendChoice& choice, SourceContext& ctx);
// One line for `wandrecd --check`: what the chosen back end's options select.
std::string describe_camera(const BackendChoice& choice);
std::string describe_buttons(const BackendChoice& choice);
// Null when no status LED is configured (choice.name empty).
std::unique_ptr<StatusLed> make_status_led(const BackendChoice& choice);

}  // namespace wandrec::drivers
