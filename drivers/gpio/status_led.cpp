#include "drivers/gpio/status_led.hpp"

#include <stdexcept>

#ifdef WANDREC_HAVE_GPIOD
#include "drivers/gpio/gpio_led.hpp"
#endif

namespace wandrec::drivers {

#ifdef WANDREC_HAVE_GPIOD
namespace {
class GpioStatusLed final : public StatusLed {
 public:
  explicit GpioStatusLed(const GpioLedOptions& options) : led_(options) {}
  void set_state(LedState state) override { led_.set_state(state); }
  std::string describe() const override { return led_.describe(); }

 private:
  GpioLed led_;
};
}  // namespace

std::unique_ptr<StatusLed> open_status_led(const GpioLedOptions& options) {
  return std::make_unique<GpioStatusLed>(options);
}
#else
std::unique_ptr<StatusLed> open_status_led(const GpioLedOptions&) {
  throw std::runtime_error("[led]: this wandrecd is built without GPIO support");
}
#endif

}  // namespace wandrec::drivers
