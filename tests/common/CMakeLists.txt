# SPDX-License-Identifier: MIT
wandrec_add_test(NAME test_common SOURCES test_toml_reader.cpp test_atomic_file.cpp test_number_format.cpp
                 test_csv_reader.cpp test_heap_reuse.cpp
                 LIBS wandrec_common LABELS unit)
