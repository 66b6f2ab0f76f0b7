# Driver unit tests: pure parts (wand-link parser, debounce, LED patterns,
# pixel conversions, option parsing) and the fd transport over a pty. The
# hardware paths themselves are exercised by tests/hil.
wandrec_add_test(NAME test_wand_link SOURCES test_wand_link.cpp test_wand_link_source.cpp
                 LIBS wandrec_serial wandrec_common LABELS unit)
wandrec_add_test(NAME test_gpio_logic SOURCES test_gpio_logic.cpp
                 LIBS wandrec_gpio wandrec_common LABELS unit)
wandrec_add_test(NAME test_v4l2_convert SOURCES test_v4l2_convert.cpp
                 LIBS wandrec_v4l2 wandrec_common PkgConfig::LIBJPEG LABELS unit)
wandrec_add_test(NAME test_libcamera_options SOURCES test_libcamera_options.cpp
                 LIBS wandrec_libcamera wandrec_common LABELS unit)
