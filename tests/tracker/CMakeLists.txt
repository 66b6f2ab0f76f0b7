# SPDX-License-Identifier: MIT
wandrec_add_test(NAME test_tracker
                 SOURCES test_cube_model.cpp test_camera_model.cpp test_renderer.cpp
                         test_cube_tracker.cpp test_calibration.cpp test_replay_data.cpp
                 LIBS wandrec_tracker wandrec_replay wandrec_pipeline_io LABELS unit
                 # ~8 s per test here; the loaded 2-core CI machine under ASan needs headroom
                 TIMEOUT 300)
# `wandrec render`, `track` and `calibrate` as processes, against the
# rendered truth (tests/tracker/test_cli_track.cpp).
wandrec_add_test(NAME test_tracker_cli SOURCES test_cli_track.cpp
                 LIBS wandrec_tracker wandrec_pipeline_io LABELS integration TIMEOUT 300)
add_dependencies(test_tracker_cli wandrec)
