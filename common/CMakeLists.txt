# SPDX-License-Identifier: MIT
# wandrec_common: small pieces every module uses — crash-safe file writes,
# round-trip number formatting, strict TOML reading. No hardware, no network.
add_library(wandrec_common atomic_file.cpp number_format.cpp toml_reader.cpp)
target_link_libraries(wandrec_common PUBLIC tomlplusplus::tomlplusplus)
