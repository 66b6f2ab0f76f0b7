# SPDX-License-Identifier: MIT
wandrec_add_test(NAME test_daemon_core SOURCES test_journal.cpp test_take_machine.cpp
                 test_take_record.cpp test_take_samples.cpp
                 LIBS wandrec_daemon_core LABELS unit)
wandrec_add_test(NAME test_replay SOURCES test_replay_sources.cpp
                 LIBS wandrec_replay OpenCV::imgcodecs OpenCV::core LABELS unit)
wandrec_add_test(NAME test_daemon SOURCES test_config.cpp test_control.cpp test_graph.cpp test_led_state.cpp
                 test_session_processor.cpp test_session_store.cpp
                 LIBS wandrec_daemon LABELS unit)
