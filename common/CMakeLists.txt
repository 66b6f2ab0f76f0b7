# SPDX-License-Identifier: MIT
# wandrec_common_base: what even the pipeline core may use — the input
# error type and round-trip number formatting. No file I/O, no libraries.
add_library(wandrec_common_base input_error.cpp number_format.cpp)

# wandrec_common: small pieces every other module uses — crash-safe file
# writes, the CSV row reader, strict TOML reading, the allocator settings of
# repeated runs. No hardware, no network.
add_library(wandrec_common atomic_file.cpp csv_reader.cpp heap_reuse.cpp toml_reader.cpp)
target_link_libraries(wandrec_common PUBLIC wandrec_common_base tomlplusplus::tomlplusplus)
