# SPDX-License-Identifier: MIT
# Whole-chain tests: wandrecd and `wandrec receive` run as processes on
# loopback, on frames rendered by `wandrec render` (label integration).
wandrec_add_test(NAME test_integration_daemon
                 SOURCES test_daemon_chain.cpp process_runner.cpp
                 LIBS wandrec_daemon_core wandrec_pipeline_io nlohmann_json::nlohmann_json
                      wandrec_asio PkgConfig::MOSQUITTO
                 LABELS integration TIMEOUT 180)
add_dependencies(test_integration_daemon wandrecd wandrec)
# The receiver's MQTT fan-out: `wandrec receive --mqtt`, an uploader, a real
# mosquitto on loopback restarted twice, 50 subscribers.
wandrec_add_test(NAME test_integration_mqtt
                 SOURCES test_mqtt_fanout.cpp process_runner.cpp
                 LIBS wandrec_net wandrec_asio PkgConfig::MOSQUITTO nlohmann_json::nlohmann_json
                 LABELS integration TIMEOUT 120)
add_dependencies(test_integration_mqtt wandrec)
