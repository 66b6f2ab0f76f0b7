# SPDX-License-Identifier: MIT
# wandrec_net: the upload protocol (docs/protocol.md), the crash-safe outbox,
# the uploader (client, own thread), the reference receiver (server, on a
# caller's asio::io_context, hence Asio is a public dependency), both over
# mutual TLS 1.3 (asio::ssl, OpenSSL), and the PKI that makes their keys.
add_library(wandrec_net protocol.cpp outbox.cpp uploader.cpp file_store.cpp receiver.cpp tls.cpp
                        pki.cpp)
target_link_libraries(wandrec_net PUBLIC wandrec_common wandrec_asio spdlog::spdlog
                                  PRIVATE OpenSSL::SSL OpenSSL::Crypto)
# GCC 12 at -O2 reports a false -Wmismatched-new-delete inside Asio's
# coroutine frame (awaitable_frame_base::operator delete); the allocation and
# deallocation are Asio's own matching pair.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(receiver.cpp uploader.cpp PROPERTIES COMPILE_OPTIONS -Wno-mismatched-new-delete)
endif()

# wandrec_mqtt: publishing to an MQTT broker (libmosquitto), retained QoS 1
# with reconnects and QoS 0 without waiting; the receiver's fan-out of
# stored takes (take_publisher) and the daemon's live pose stream
# (live_publisher). A library of its own, so only its users link libmosquitto.
add_library(wandrec_mqtt mqtt_publisher.cpp take_publisher.cpp live_publisher.cpp)
target_link_libraries(wandrec_mqtt PUBLIC wandrec_net PRIVATE PkgConfig::MOSQUITTO
                                   nlohmann_json::nlohmann_json spdlog::spdlog)
