# SPDX-License-Identifier: MIT
# wandrecd and its library. The daemon is the only module that links all others.
# daemon/net/ (wandrec_net: upload protocol, outbox, uploader, receiver) is its own library.
add_subdirectory(net)

# Hardware-free core of the recorder: journal, take state machine, take
# life cycle, what a journal means for the pipeline.
add_library(wandrec_daemon_core
  crc32.cpp
  journal.cpp
  take_machine.cpp
  take_record.cpp
  take_samples.cpp
)
target_link_libraries(wandrec_daemon_core
  PUBLIC wandrec_common wandrec_drivers wandrec_pipeline Eigen3::Eigen nlohmann_json::nlohmann_json)

# The daemon assembled: config, sources, the stage graph (graph/), recorder,
# processing, control socket, systemd notification, logging.
add_library(wandrec_daemon
  config.cpp
  config_check.cpp
  control_client.cpp
  control_commands.cpp
  control_server.cpp
  daemon.cpp
  graph/graph.cpp
  graph/latest_frame_slot.cpp
  graph/luma_converter.cpp
  graph/recorder_inbox.cpp
  graph/tracker_sink.cpp
  led_state.cpp
  logging.cpp
  outbox_view.cpp
  processing_worker.cpp
  recorder.cpp
  service_notify.cpp
  session_processor.cpp
  session_store.cpp
  spool_lock.cpp
  sources.cpp
)
target_link_libraries(wandrec_daemon
  PUBLIC wandrec_daemon_core wandrec_backends wandrec_pipeline_io wandrec_emit wandrec_tracker
         wandrec_net wandrec_mqtt wandrec_asio nlohmann_json::nlohmann_json
  PRIVATE spdlog::spdlog PkgConfig::SYSTEMD)

add_executable(wandrecd wandrecd_main.cpp)
target_link_libraries(wandrecd PRIVATE wandrec_daemon CLI11::CLI11 spdlog::spdlog)
