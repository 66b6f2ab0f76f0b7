# SPDX-License-Identifier: MIT
wandrec_add_test(NAME test_bezier SOURCES test_bezier.cpp LIBS wandrec_pipeline LABELS unit)
wandrec_add_test(NAME test_cli SOURCES test_cli.cpp LABELS unit)
add_dependencies(test_cli wandrec wandrecd)
wandrec_add_test(NAME test_layering SOURCES test_layering.cpp LABELS unit)
