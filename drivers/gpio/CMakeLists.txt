# SPDX-License-Identifier: MIT
# wandrec_gpio: option parsing, the pure debouncer, LED patterns and the
# back-end description (gpio_backend) always; the libgpiod 1.6 button source and LED driver
# only with WANDREC_WITH_GPIOD.
add_library(wandrec_gpio
  gpio_backend.cpp
  gpio_options.cpp
  led_pattern.cpp
)
target_link_libraries(wandrec_gpio PUBLIC wandrec_drivers wandrec_common PRIVATE spdlog::spdlog)
if(WANDREC_WITH_GPIOD)
  target_sources(wandrec_gpio PRIVATE gpio_lines.cpp gpio_buttons.cpp gpio_led.cpp)
  target_link_libraries(wandrec_gpio PRIVATE PkgConfig::GPIODCXX)
  target_compile_definitions(wandrec_gpio PUBLIC WANDREC_HAVE_GPIOD=1)
endif()
