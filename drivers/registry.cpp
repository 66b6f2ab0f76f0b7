// SPDX-License-Identifier: MIT
#include "drivers/registry.hpp"

#include <stdexcept>

#include "drivers/gpio/gpio_backend.hpp"
#include "drivers/libcamera/libcamera_backend.hpp"
#include "drivers/replay/replay_backend.hpp"
#include "drivers/serial/serial_backend.hpp"
#include "drivers/v4l2/v4l2_backend.hpp"

namespace wandrec::drivers {
namespace {

template <class Product>
std::unique_ptr<Product> make(const std::vector<Backend<Product>>& backends, const char* key,
                              const BackendChoice& choice, SourceContext& ctx) {
  const Backend<Product>* b = find_backend(backends, choice.name);
  if (!b) throw std::runtime_error(std::string(key) + " \"" + choice.name + "\" is unknown");
  if (!b->built_in()) {
    throw std::runtime_error(std::string(key) + " \"" + choice.name +
                             "\" is not built into this wandrecd");
  }
  return b->make(choice.options, ctx);
}

template <class Product>
std::string describe(const std::vector<Backend<Product>>& backends, const BackendChoice& choice) {
  const Backend<Product>* b = find_backend(backends, choice.name);
  return b && choice.options.has_value() ? b->describe(choice.options) : "";
}

}  // namespace

const Registry& registry() {
  static const Registry r{
      {replay_camera_backend(), v4l2_backend(), libcamera_backend()},
      {replay_button_backend(), gpio_button_backend(), serial_backend()},
      {gpio_led_backend()},
  };
  return r;
}

std::unique_ptr<FrameSource> make_camera(const BackendChoice& choice, SourceContext& ctx) {
  return make(registry().cameras, "camera.source", choice, ctx);
}

std::unique_ptr<EventSource> make_buttons(const BackendChoice& choice, SourceContext& ctx) {
  return make(registry().buttons, "buttons.source", choice, ctx);
}

std::string describe_camera(const BackendChoice& choice) {
  return describe(registry().cameras, choice);
}

std::string describe_buttons(const BackendChoice& choice) {
  return describe(registry().buttons, choice);
}

std::unique_ptr<StatusLed> make_status_led(const BackendChoice& choice) {
  if (choice.name.empty()) return nullptr;
  SourceContext unused;
  return make(registry().status_leds, "[led]", choice, unused);
}

}  // namespace wandrec::drivers
