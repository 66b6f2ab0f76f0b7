# SPDX-License-Identifier: MIT
# Driver unit tests: pure parts (wand-link parser, debounce, LED patterns,
# luma conversion and buffer pool, option parsing) and the fd transport over a pty. The
# hardware paths themselves are exercised by tests/hil.
wandrec_add_test(NAME test_wand_link SOURCES test_wand_link.cpp test_wand_link_source.cpp
                 LIBS wandrec_serial wandrec_common LABELS unit)
wandrec_add_test(NAME test_gpio_logic SOURCES test_gpio_logic.cpp
                 LIBS wandrec_gpio wandrec_common LABELS unit)
wandrec_add_test(NAME test_luma SOURCES test_luma.cpp
                 LIBS wandrec_drivers PkgConfig::LIBJPEG LABELS unit)
wandrec_add_test(NAME test_v4l2_options SOURCES test_v4l2_options.cpp
                 LIBS wandrec_v4l2 wandrec_common LABELS unit)
wandrec_add_test(NAME test_registry SOURCES test_registry.cpp
                 LIBS wandrec_backends wandrec_common LABELS unit)
wandrec_add_test(NAME test_libcamera_options SOURCES test_libcamera_options.cpp
                 LIBS wandrec_backends wandrec_libcamera wandrec_common LABELS unit)
