# SPDX-License-Identifier: MIT
# wandrec_net: protocol, outbox and store (unit); uploader against the
# receiver over loopback and the `wandrec receive` CLI, the MQTT publisher
# against a real broker (integration).
wandrec_add_test(NAME test_net_unit
                 SOURCES test_protocol.cpp test_protocol_fuzz.cpp test_outbox.cpp test_file_store.cpp
                         test_backoff.cpp test_pki.cpp
                 LIBS wandrec_net wandrec_asio LABELS unit TIMEOUT 60)
wandrec_add_test(NAME test_net_socket SOURCES test_receiver.cpp test_uploader.cpp test_uploader_lies.cpp
                 LIBS wandrec_net wandrec_asio LABELS integration TIMEOUT 60)
wandrec_add_test(NAME test_net_cli SOURCES test_cli_receive.cpp
                 LIBS wandrec_net wandrec_asio LABELS integration TIMEOUT 60)
add_dependencies(test_net_cli wandrec)
# MqttPublisher, TakePublisher and LivePublisher against a real mosquitto started on a
# loopback port.
wandrec_add_test(NAME test_net_mqtt SOURCES test_mqtt_publisher.cpp test_mqtt_takes.cpp test_mqtt_live.cpp
                         test_mqtt_tls.cpp
                 LIBS wandrec_mqtt wandrec_asio PkgConfig::MOSQUITTO nlohmann_json::nlohmann_json
                 LABELS integration TIMEOUT 90)
