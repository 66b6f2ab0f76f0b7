# SPDX-License-Identifier: MIT
# The `wandrec` CLI. Every tools/cmd_<name>.cpp is one self-registering
# subcommand (see command.hpp); adding a file adds a subcommand.
file(GLOB WANDREC_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(wandrec main.cpp ${WANDREC_CLI_COMMANDS})
target_link_libraries(wandrec PRIVATE CLI11::CLI11 wandrec_pipeline_io wandrec_emit wandrec_tracker wandrec_frame_write wandrec_drivers wandrec_replay
                                      wandrec_studio wandrec_daemon wandrec_net wandrec_mqtt)
