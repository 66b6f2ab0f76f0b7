# SPDX-License-Identifier: MIT
wandrec_add_test(NAME test_pipeline
  SOURCES test_csv.cpp test_params.cpp test_stages.cpp test_smoothing.cpp test_keyframes.cpp
          test_experiments.cpp test_properties.cpp test_tum.cpp test_process.cpp test_turns.cpp
          test_breaks.cpp test_yardstick.cpp test_gate.cpp test_auto_smoothing.cpp
  LIBS wandrec_pipeline_io LABELS unit)
# The methods compared on every case, the TUM trajectories included (tens of
# seconds unoptimised, over a minute under load): docs/pipeline.md's table.
wandrec_add_test(NAME test_methods SOURCES test_methods.cpp LIBS wandrec_pipeline_io
                 LABELS integration TIMEOUT 300)
wandrec_add_test(NAME test_cmd_process SOURCES test_cmd_process.cpp
                 LIBS nlohmann_json::nlohmann_json Eigen3::Eigen LABELS unit)
add_dependencies(test_cmd_process wandrec)
